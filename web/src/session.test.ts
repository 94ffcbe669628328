import { describe, expect, it } from 'vitest';
import { describeEvent } from './protocol';
import { eventKind } from './session';

describe('events as messages', () => {
  it('sorts events into the kinds the message filter shows', () => {
    expect(eventKind('touch')).toBe('contact');
    expect(eventKind('release')).toBe('contact');
    expect(eventKind('drag_started')).toBe('contact');
    expect(eventKind('limit_hit')).toBe('event');
    expect(eventKind('impulse')).toBe('event');
    expect(eventKind('object_lost')).toBe('error');
    expect(eventKind('estop')).toBe('error');
  });

  it('says what an object_lost event means', () => {
    expect(describeEvent({ seq: 1, t_s: 2, type: 'object_lost', values: [] })).toMatch(/^object lost: .*reset/);
  });
});
