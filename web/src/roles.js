// Column roles: which CSV columns are a stage's inputs (sensor readings, 1 or 2 angles) and
// which is its target (the reading of the better sensor above it). The default names are
// API.md's; anything else the user maps in the Data view.
export const KNOWN_LAYOUTS = [
  { kind: 'bench vs reference (2-D)', columns: ['ptb_z', 'ptb_x', 'theo_z', 'theo_x'], inputs: ['ptb_z', 'ptb_x'], target: 'theo_z', meanDim: 0 },
  { kind: 'device vs bench (2-D)', columns: ['cpa_z', 'cpa_x', 'ptb_z', 'ptb_x'], inputs: ['cpa_z', 'cpa_x'], target: 'ptb_z', meanDim: 0 },
  { kind: 'alignment', columns: ['phi_z', 'phi_x', 'x_ops', 'y_ops', 'dtheta_z', 'dtheta_x'], inputs: ['x_ops', 'y_ops'], target: 'dtheta_z', meanDim: null },
  { kind: 'bench vs reference (1-D)', columns: ['y2', 'y3'], inputs: ['y2'], target: 'y3', meanDim: 0 },
  { kind: 'device vs bench (1-D)', columns: ['y1', 'y2'], inputs: ['y1'], target: 'y2', meanDim: 0 },
  { kind: 'Hall raw', columns: ['d1', 'd2'], inputs: ['d1'], target: 'd2', meanDim: null },
];

// The first layout all of whose columns are present (case-insensitive); otherwise the first
// column as input and the second as target, flagged as a guess.
export function detectRoles(columns) {
  const lower = columns.map((c) => c.toLowerCase());
  const find = (name) => columns[lower.indexOf(name)];
  for (const l of KNOWN_LAYOUTS) {
    if (l.columns.every((c) => lower.includes(c))) {
      return { kind: l.kind, inputs: l.inputs.map(find), target: find(l.target), meanDim: l.meanDim, guessed: false };
    }
  }
  return { kind: 'unrecognised columns', inputs: columns.slice(0, 1), target: columns[1] ?? columns[0], meanDim: 0, guessed: true };
}
