import { describe, expect, it } from 'vitest';
import { bindingFor, keyBindings } from './keys';

describe('key bindings', () => {
  it('maps keys to actions, Shift where a binding asks for it', () => {
    expect(bindingFor({ key: ' ', shiftKey: false })?.action).toBe('pause');
    expect(bindingFor({ key: 'ArrowRight', shiftKey: false })?.action).toBe('step');
    expect(bindingFor({ key: 'ArrowRight', shiftKey: true })?.action).toBe('step100');
    expect(bindingFor({ key: '?', shiftKey: true })?.action).toBe('help');
    expect(bindingFor({ key: 'P', shiftKey: true })?.action).toBe('push');
    expect(bindingFor({ key: 'Escape', shiftKey: false })?.action).toBe('estop');
    expect(bindingFor({ key: 'ArrowLeft', shiftKey: false })?.action).toBe('replay-back');
    expect(bindingFor({ key: 'ArrowLeft', shiftKey: true })?.action).toBe('replay-back-1s');
    expect(bindingFor({ key: '[', shiftKey: false })?.action).toBe('event-prev');
    expect(bindingFor({ key: ']', shiftKey: false })?.action).toBe('event-next');
    expect(bindingFor({ key: 'End', shiftKey: false })?.action).toBe('live');
    expect(bindingFor({ key: 'L', shiftKey: true })?.action).toBe('live');
  });

  it('leaves other keys and browser shortcuts alone', () => {
    expect(bindingFor({ key: 'x', shiftKey: false })).toBeNull();
    expect(bindingFor({ key: 'r', shiftKey: false, ctrlKey: true })).toBeNull(); // Ctrl+R reloads
  });

  it('every action has exactly one help line per key combination', () => {
    const seen = new Set<string>();
    for (const b of keyBindings)
      for (const k of b.keys) {
        const id = `${k}/${b.shift ?? 'any'}`;
        expect(seen.has(id), id).toBe(false);
        seen.add(id);
      }
  });
});
