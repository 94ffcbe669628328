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
    expect(eventKind('grasp_refused')).toBe('error');
  });

  it('says what an object_lost event means', () => {
    expect(describeEvent({ seq: 1, t_s: 2, type: 'object_lost', values: [] })).toMatch(/^object lost: .*reset/);
  });

  it('says why a grasp was refused, with the figures', () => {
    const e = { seq: 1, t_s: 0, type: 'grasp_refused', values: [0.3, 0.142, 0.01, 0.3, 2.94, 9] };
    expect(describeEvent(e)).toBe(
      'grasp refused: the object is 30.0 cm wide and 30.0 cm tall, weighs 2.94 N; this hand spans 1.0 cm to 14.2 cm and holds 9.00 N',
    );
  });
});
