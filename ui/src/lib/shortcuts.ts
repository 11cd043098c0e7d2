// Keyboard shortcuts: one table feeds both the key handler and the "?" overlay, so the list
// shown is the list that works.

export type Action =
  | 'menu-import' | 'menu-landmarks' | 'menu-cells' | 'menu-simulate' | 'menu-save' | 'menu-optimise'
  | 'help' | 'escape' | 'undo' | 'redo' | 'save' | 'tool-landmark' | 'tool-polygon' | 'tool-cell'
  | 'fit' | 'toggle-mesh' | 'toggle-cloud' | 'sim-toggle' | 'state-prev' | 'state-next';

export interface Shortcut {
  keys: string;
  what: string;
  action: Action;
  /** KeyboardEvent.key values (case-insensitive for letters) */
  key: string[];
  ctrl?: boolean;
  shift?: boolean;
}

export const kShortcuts: Shortcut[] = [
  { keys: '1 … 6', what: 'Import, Landmarks, Cells, Simulate, Save, Optimise', action: 'menu-import', key: [] },
  { keys: '?', what: 'This list', action: 'help', key: ['?'] },
  { keys: 'Esc', what: 'Leave the active tool, drop an unfinished polygon, close this list', action: 'escape', key: ['Escape'] },
  { keys: 'Ctrl+Z', what: 'Undo the last landmark edit', action: 'undo', key: ['z'], ctrl: true },
  { keys: 'Ctrl+Shift+Z / Ctrl+Y', what: 'Redo the landmark edit', action: 'redo', key: ['z'], ctrl: true, shift: true },
  { keys: 'Ctrl+S', what: 'Save the session', action: 'save', key: ['s'], ctrl: true },
  { keys: 'A', what: 'Tool: add a landmark where you click', action: 'tool-landmark', key: ['a'] },
  { keys: 'P', what: 'Tool: draw a selection polygon (click the first pin again to close it)', action: 'tool-polygon', key: ['p'] },
  { keys: 'C', what: 'Tool: place a cell of the type chosen in Cells where you click', action: 'tool-cell', key: ['c'] },
  { keys: 'F', what: 'Fit the view to the voxels', action: 'fit', key: ['f'] },
  { keys: 'M', what: 'Show or hide the tissue mesh', action: 'toggle-mesh', key: ['m'] },
  { keys: 'V', what: 'Show or hide the voxel cloud', action: 'toggle-cloud', key: ['v'] },
  { keys: 'Space', what: 'Start or pause the simulation', action: 'sim-toggle', key: [' '] },
  { keys: '[ / ]', what: 'The previous / next state of the time series', action: 'state-prev', key: ['['] },
];

const kMenuKeys: Action[] = ['menu-import', 'menu-landmarks', 'menu-cells', 'menu-simulate', 'menu-save', 'menu-optimise'];

export interface KeyLike {
  key: string;
  ctrlKey: boolean;
  metaKey: boolean;
  shiftKey: boolean;
  altKey: boolean;
}

/** The action of a key press, or null. Typing in a field never triggers one (the caller passes
 *  `inField`), except Escape and Ctrl+S. */
export function actionFor(e: KeyLike, inField: boolean): Action | null {
  const ctrl = e.ctrlKey || e.metaKey;
  const key = e.key.length === 1 ? e.key.toLowerCase() : e.key;
  if (key === 'Escape') return 'escape';
  if (ctrl && key === 's') return 'save';
  if (inField || e.altKey) return null;
  if (ctrl && key === 'z') return e.shiftKey ? 'redo' : 'undo';
  if (ctrl && key === 'y') return 'redo';
  if (ctrl) return null;
  if (/^[1-6]$/.test(key)) return kMenuKeys[Number(key) - 1];
  if (key === '?') return 'help';
  if (key === ']') return 'state-next';
  for (const s of kShortcuts) if (!s.ctrl && s.key.includes(key)) return s.action;
  return null;
}
