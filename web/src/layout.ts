// The page's layout: the dock on the left (panel and messages; it shrinks to a strip when the
// panel is closed), the 3D view, and the plot column on the right, which a bar resizes (its width
// is remembered). Nothing lies over the 3D view but its own labels and the HUD line at its foot.

const WIDTH_KEY = 'graspd.plotColumn_px';

/// The dock's collapsed state (the panel's root title opens and closes it).
export function setDockCollapsed(collapsed: boolean): void {
  document.getElementById('dock')?.classList.toggle('collapsed', collapsed);
}

/// The splitter left of the plot column: drag to resize (240 px to 60 % of the window).
export function installSplitter(splitter: HTMLElement, column: HTMLElement): void {
  const clamp = (w: number) => Math.round(Math.max(240, Math.min(w, window.innerWidth * 0.6)));
  const saved = Number(localStorage.getItem(WIDTH_KEY));
  if (saved > 0) column.style.flexBasis = `${clamp(saved)}px`;
  let dragging = false;
  splitter.addEventListener('pointerdown', (ev) => {
    dragging = true;
    splitter.setPointerCapture(ev.pointerId);
    splitter.classList.add('active');
    ev.preventDefault();
  });
  splitter.addEventListener('pointermove', (ev) => {
    if (!dragging) return;
    const right = column.getBoundingClientRect().right;
    column.style.flexBasis = `${clamp(right - ev.clientX)}px`;
  });
  const end = () => {
    if (!dragging) return;
    dragging = false;
    splitter.classList.remove('active');
    localStorage.setItem(WIDTH_KEY, String(column.getBoundingClientRect().width));
  };
  splitter.addEventListener('pointerup', end);
  splitter.addEventListener('pointercancel', end);
  splitter.addEventListener('dblclick', () => {
    column.style.flexBasis = '';
    localStorage.removeItem(WIDTH_KEY);
  });
}
