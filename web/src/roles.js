// Column roles: which CSV columns are a stage's inputs (sensor readings, 1 or 2 angles) and
// which are its targets (the readings of the better sensor above it). A stage has one target
// per output axis: stage 0's are the reference instrument's readings (theo_z, theo_x), a later
// stage's are the readings of the sensor above — the previous stage's input columns, found
// here by name (`chainTargets`), so the stages chain. The default names are those of pkg/README.md;
// anything else the user maps in the Data view.
export const KNOWN_LAYOUTS = [
  { kind: 'bench vs reference (2-D)', columns: ['ptb_z', 'ptb_x', 'theo_z', 'theo_x'], inputs: ['ptb_z', 'ptb_x'], targets: ['theo_z', 'theo_x'], meanDim: 0 },
  { kind: 'device vs bench (2-D)', columns: ['cpa_z', 'cpa_x', 'ptb_z', 'ptb_x'], inputs: ['cpa_z', 'cpa_x'], targets: ['ptb_z', 'ptb_x'], meanDim: 0 },
  { kind: 'alignment', columns: ['phi_z', 'phi_x', 'x_ops', 'y_ops', 'dtheta_z', 'dtheta_x'], inputs: ['x_ops', 'y_ops'], targets: ['dtheta_z'], meanDim: null },
  { kind: 'bench vs reference (1-D)', columns: ['y2', 'y3'], inputs: ['y2'], targets: ['y3'], meanDim: 0 },
  { kind: 'device vs bench (1-D)', columns: ['y1', 'y2'], inputs: ['y1'], targets: ['y2'], meanDim: 0 },
];

// Hall encoder signals (thesis App. C.2): d1 ≈ sin ψ and d2 ≈ cos ψ of the motor phase ψ.
// They are not a stage's input: the Hall view decodes them to the rotor angle (eq. C.2–C.3)
// and adds it as the column HALL_ANGLE, which is then the stage's input against a reference
// angle (one of HALL_REFERENCES by name, e.g. the Renishaw encoder's φ_ren of App. C.3).
export const HALL_ANGLE = 'hall_phi';
export const HALL_REFERENCES = ['ref', 'reference', 'phi_ref', 'phi_ren', 'renishaw', 'encoder'];
// The tooth count of simulateCpa and the CPA view (4); the single-axis CPA of App. C.1 has 131.
export const DEFAULT_TEETH = 4;
export const isHallSignals = (columns) => ['d1', 'd2'].every((c) => columns.some((x) => x.toLowerCase() === c));
export const hallReference = (columns) => HALL_REFERENCES.map((r) => columns.find((c) => c.toLowerCase() === r)).find((c) => c !== undefined) ?? null;

// Roles by the words of a column's name (case-insensitive; the name split at anything not a
// letter or digit, so `reference_deg`, `Stepper position [deg]` and `fActPosition (Resolver)`
// all have their words): the position the sensor is calibrated against, the sensor under
// test, and the velocity of the motion (a record of sweeps: its sign is the direction).
//   reference: reference, ref, stepper, counter (a stepper's step count), commanded, setpoint
//   sensor:    sensor, resolver, encoder, reading, measured
//   velocity:  velocity, vel, speed
// A time column is the parser's (`timeColumn`). The Hall view's HALL_REFERENCES (`encoder`
// among them) are another layout: they apply only to files of Hall signals.
export const ROLE_WORDS = {
  reference: ['reference', 'ref', 'stepper', 'counter', 'commanded', 'setpoint'],
  sensor: ['sensor', 'resolver', 'encoder', 'reading', 'measured'],
  velocity: ['velocity', 'vel', 'speed'],
};
const words = (name) => String(name).toLowerCase().split(/[^\p{L}\p{N}]+/u).filter(Boolean);
// The first column (not in `skip`) one of whose words is a `role` word, else null.
export function columnByRole(columns, role, skip = new Set()) {
  return columns.find((c) => !skip.has(c) && words(c).some((w) => ROLE_WORDS[role].includes(w))) ?? null;
}

// The columns of a record of sweeps: reference, sensor (angles: not in `notAngle`), velocity
// and time (`timeColumn`); each null when no column is named for it.
export function sweepColumns(columns, { timeColumn = null, notAngle = new Set() } = {}) {
  const skip = new Set([...notAngle, ...(timeColumn ? [timeColumn] : [])]);
  const reference = columnByRole(columns, 'reference', skip);
  const sensor = columnByRole(columns, 'sensor', new Set([...skip, reference]));
  const velocity = columnByRole(columns, 'velocity', new Set([reference, sensor, timeColumn]));
  return { reference, sensor, velocity, time: timeColumn };
}

// The first layout all of whose columns are present (case-insensitive); then Hall signals
// (`hall: true`, no stage until decoded; once decoded, hall_phi against the reference);
// then a sensor and a reference column by name (ROLE_WORDS: the sensor is the input, the
// reference the target); otherwise the first column as input and the second as target,
// flagged as a guess. Both of the last leave out the columns in `skip` (the time column,
// columns whose unit is no angle) when at least one other column is left.
export function detectRoles(columns, skip = new Set()) {
  const lower = columns.map((c) => c.toLowerCase());
  const find = (name) => columns[lower.indexOf(name)];
  for (const l of KNOWN_LAYOUTS) {
    if (l.columns.every((c) => lower.includes(c))) {
      const targets = l.targets.map(find);
      return { kind: l.kind, inputs: l.inputs.map(find), targets, target: targets[0], meanDim: l.meanDim, guessed: false };
    }
  }
  if (isHallSignals(columns)) {
    if (!lower.includes(HALL_ANGLE)) return { kind: 'Hall signals', hall: true, inputs: [], targets: [], target: null, meanDim: null, guessed: false };
    const named = hallReference(columns);
    const ref = named ?? columns.find((c) => !['d1', 'd2', HALL_ANGLE].includes(c.toLowerCase())) ?? find('d1');
    return { kind: 'Hall angle vs reference', inputs: [find(HALL_ANGLE)], targets: [ref], target: ref, meanDim: 0, guessed: !named };
  }
  const named = sweepColumns(columns, { notAngle: skip });
  if (named.reference && named.sensor) {
    return { kind: 'sensor vs reference (by name)', inputs: [named.sensor], targets: [named.reference], target: named.reference, meanDim: 0, guessed: false };
  }
  const angles = columns.filter((c) => !skip.has(c));
  const pick = angles.length ? angles : columns;
  const target = pick[1] ?? pick[0];
  return { kind: 'unrecognised columns', inputs: pick.slice(0, 1), targets: [target], target, meanDim: 0, guessed: true };
}

// A later stage's targets are the readings of the sensor above: the previous stage's input
// columns, by name (case-insensitive) in this stage's file. Null when one is missing (the
// user maps them by hand; the Fit view says which are missing).
export function chainTargets(previousInputs, columns) {
  const lower = columns.map((c) => c.toLowerCase());
  const found = previousInputs.map((c) => columns[lower.indexOf(c.toLowerCase())]);
  return found.every((c) => c !== undefined) ? found : null;
}

// The output axis a column stands for: the suffix after its last "_" (theo_z → z), else
// the column itself.
export function axisName(column) {
  const m = /_([^_]+)$/.exec(column || '');
  return m ? m[1] : String(column);
}
