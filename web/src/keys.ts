// The keyboard: one table of bindings, which both the keydown handler and the help overlay
// (`?`) read, so the help lists exactly what the keys do. The mouse actions are listed here too.

export type KeyAction =
  | 'pause'
  | 'step'
  | 'step100'
  | 'reset'
  | 'estop'
  | 'push'
  | 'random'
  | 'camera-front'
  | 'camera-side'
  | 'camera-top'
  | 'camera-default'
  | 'camera-follow'
  | 'help'
  | 'replay-back'
  | 'replay-back-1s'
  | 'replay-play'
  | 'event-prev'
  | 'event-next'
  | 'live';

export interface KeyBinding {
  /// KeyboardEvent.key values that trigger it.
  keys: string[];
  shift?: boolean;
  /// As the help shows it.
  label: string;
  action: KeyAction;
  help: string;
}

export const keyBindings: KeyBinding[] = [
  { keys: [' '], label: 'Space', action: 'pause', help: 'pause / resume the session; while replaying: play / pause the replay' },
  { keys: ['ArrowRight'], label: '→', action: 'step', help: 'one 1 ms tick (while paused); while replaying: one frame forward' },
  { keys: ['ArrowRight'], shift: true, label: 'Shift+→', action: 'step100', help: '100 ticks; while replaying: 1 s forward' },
  { keys: ['ArrowLeft'], label: '←', action: 'replay-back', help: 'replay: one frame back (from live: the newest frame, the timeline under the view)' },
  { keys: ['ArrowLeft'], shift: true, label: 'Shift+←', action: 'replay-back-1s', help: 'replay: 1 s back' },
  { keys: ['k', 'K'], label: 'K', action: 'replay-play', help: 'replay: play / pause (from live: from 5 s back)' },
  { keys: ['['], label: '[', action: 'event-prev', help: 'replay: the previous event (touch, push or fault; the marks on the timeline)' },
  { keys: [']'], label: ']', action: 'event-next', help: 'replay: the next event' },
  { keys: ['l', 'L', 'End'], label: 'L / End', action: 'live', help: 'live again (leaves the replay or a replayed file)' },
  { keys: ['Backspace'], label: 'Backspace', action: 'reset', help: "back to the scenario's start" },
  { keys: ['Escape'], label: 'Esc', action: 'estop', help: 'emergency stop (physical session: the safety layer holds the robot until "recover"; kinematic: pause); also closes this help' },
  { keys: ['p', 'P'], label: 'P', action: 'push', help: 'push the object sideways (+y) by the Δv in the panel' },
  { keys: ['r', 'R'], label: 'R', action: 'random', help: 'a push of the same size in a random direction' },
  { keys: ['1'], label: '1', action: 'camera-front', help: 'camera: front (facing the robot)' },
  { keys: ['2'], label: '2', action: 'camera-side', help: "camera: side (the robot's right)" },
  { keys: ['3'], label: '3', action: 'camera-top', help: 'camera: top' },
  { keys: ['0'], label: '0', action: 'camera-default', help: 'camera: the starting view' },
  { keys: ['f', 'F'], label: 'F', action: 'camera-follow', help: 'camera: follow the hand (on / off)' },
  { keys: ['?'], label: '?', action: 'help', help: 'this help (open / close)' },
];

export const mouseBindings: { label: string; help: string }[] = [
  { label: 'drag', help: 'orbit the camera' },
  { label: 'right-drag (or Shift+drag off the object)', help: 'pan' },
  { label: 'wheel', help: 'zoom' },
  { label: 'Ctrl+drag on the object', help: 'pull it with the drag spring (⌘+drag on a Mac)' },
  { label: 'Shift+click on the object', help: 'an impulse at that point along the view ray (Δv in the panel)' },
  { label: 'click a plot legend entry', help: 'hide / show that series' },
  { label: 'drag the bar left of the plots', help: 'resize the plot column' },
];

/// The binding of a key event, or null. Shift matters only where a binding asks for it (so "?",
/// typed with Shift on most layouts, still matches).
export function bindingFor(ev: { key: string; shiftKey: boolean; ctrlKey?: boolean; altKey?: boolean; metaKey?: boolean }): KeyBinding | null {
  if (ev.ctrlKey || ev.altKey || ev.metaKey) return null;
  const candidates = keyBindings.filter((b) => b.keys.includes(ev.key));
  return candidates.find((b) => b.shift === ev.shiftKey) ?? candidates.find((b) => b.shift === undefined) ?? null;
}

/// Whether a key event comes from a text field (which keeps its keys).
export function isTyping(target: EventTarget | null): boolean {
  const t = target as HTMLElement | null;
  return !!t && (t.tagName === 'INPUT' || t.tagName === 'SELECT' || t.tagName === 'TEXTAREA' || t.isContentEditable);
}

/// Listens for the bound keys on the page (not while typing in a field) and runs their actions.
export function installKeys(actions: Record<KeyAction, () => void>, target: Document = document): void {
  target.addEventListener('keydown', (ev) => {
    if (isTyping(ev.target)) return;
    const b = bindingFor(ev);
    if (!b) return;
    ev.preventDefault();
    actions[b.action]();
  });
}
