import { describe, expect, it } from 'vitest';
import { groupLabel, MessageLog, splitTime } from './messagelog';

describe('MessageLog', () => {
  it('splits the session-time prefix off', () => {
    expect(splitTime('1.17 s: limit hit')).toEqual({ key: 'limit hit', t_s: 1.17 });
    expect(splitTime('joined session s1')).toEqual({ key: 'joined session s1', t_s: null });
  });

  it('counts repeats of one text in one entry, newest first', () => {
    const log = new MessageLog();
    for (let i = 0; i < 8; ++i) log.add(`${(1 + i * 0.1).toFixed(2)} s: limit hit`, 'event', 1000 + i);
    log.add('0.50 s: impulse 0.03 N s at (0, 0, 0) m', 'event', 2000);
    expect(log.groups.length).toBe(2);
    expect(log.groups[0].key).toMatch(/^impulse/);
    const limit = log.groups[1];
    expect(limit.count).toBe(8);
    expect(groupLabel(limit)).toBe('limit hit ×8 (1.00–1.70 s)');
    expect(log.all.length).toBe(9);
    // A repeat moves its entry back to the top.
    log.add('2.00 s: limit hit', 'event', 3000);
    expect(log.groups[0].key).toBe('limit hit');
    expect(log.groups[0].count).toBe(9);
  });

  it('keeps kinds apart and filters by kind', () => {
    const log = new MessageLog();
    log.add('0.10 s: touch f1', 'contact', 1);
    log.add('0.20 s: touch f1', 'contact', 2);
    log.add('oops', 'error', 3);
    log.add('oops', 'info', 4);
    expect(log.groups.length).toBe(3);
    expect(log.visible().map((g) => g.kind)).toEqual(['info', 'error']); // contacts hidden at first
    log.setShown('contact', true);
    log.setShown('info', false);
    expect(log.visible().map((g) => g.kind)).toEqual(['error', 'contact']);
    expect(log.counts()).toEqual({ info: 1, event: 0, contact: 2, error: 1 });
  });

  it('bounds the groups and the flat list', () => {
    const log = new MessageLog(3, 5);
    for (let i = 0; i < 10; ++i) log.add(`m${i}`, 'info', i);
    expect(log.groups.map((g) => g.text)).toEqual(['m9', 'm8', 'm7']);
    expect(log.all.length).toBe(5);
  });
});
