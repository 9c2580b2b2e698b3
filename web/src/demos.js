// Built-in demos. Each names the API it needs; one whose API is not in this build of pkg/
// is shown disabled with that reason, never faked.
import { has } from './app.js';
import { demoCsv } from './platform.js';
import { runStudy, hashOverrides } from './views/cpa.js';
import { loadHallDemo, HALL_DEMO } from './views/hall.js';

export const DEMOS = [
  {
    id: 'bench', label: 'Bench vs reference (1-D)', needs: [],
    available: () => true, note: () => 'web/demo/bench_vs_reference.csv (tests/fixtures/make_demo.py)',
    load: async (app) => { await app.openText('bench_vs_reference.csv', await demoCsv('bench_vs_reference.csv'), {}); return { fit: true }; },
  },
  {
    id: 'case2.1', label: 'Case 2.1 (simulated cascade)', needs: ['simulateCase2'],
    available: () => has('simulateCase2'), note: () => (has('simulateCase2') ? 'simulateCase2({case: "2.1"})' : 'needs simulateCase2, not in this build of pkg/'),
    load: (app) => app.loadCase2('2.1'),
  },
  {
    id: 'case2.2', label: 'Case 2.2 (simulated cascade)', needs: ['simulateCase2'],
    available: () => has('simulateCase2'), note: () => (has('simulateCase2') ? 'simulateCase2({case: "2.2"})' : 'needs simulateCase2, not in this build of pkg/'),
    load: (app) => app.loadCase2('2.2'),
  },
  {
    id: 'alignment', label: 'Alignment (OPS)', needs: ['simulateAlignmentData', 'opsDefaultGeometry'],
    available: () => has('simulateAlignmentData', 'opsDefaultGeometry'), note: () => (has('simulateAlignmentData') ? 'simulateAlignmentData(opsDefaultGeometry(), …)' : 'needs simulateAlignmentData, not in this build of pkg/'),
    load: (app) => app.loadAlignment(),
  },
  {
    // Settings from the CPA view (seed 0, 4 teeth, N1 = 6400, propagation none, product
    // kernel by default); a link may override them: #demo=cpa&n1=1600&propagation=full&….
    id: 'cpa', label: '2-DOF CPA (N1 = 6400)', needs: ['simulateCpa', 'cpaPreset', 'fitCascade', 'fitCpaLookup'],
    available: () => has('simulateCpa', 'cpaPreset', 'fitCascade', 'fitCpaLookup'), note: () => (has('simulateCpa', 'cpaPreset', 'fitCascade', 'fitCpaLookup') ? 'simulateCpa, then per axis fitCascade with cpaPreset and fitCpaLookup (CPA view)' : 'needs simulateCpa, cpaPreset, fitCascade and fitCpaLookup, not in this build of pkg/'),
    load: async () => { await runStudy({ source: 'simulate', ...hashOverrides() }); return { fit: false }; },
  },
  {
    // Raw Hall channels d1, d2 and a reference angle, simulated in closed form (views/hall.js);
    // opens the Hall view.
    id: 'hall', label: 'Hall encoder signals (App. C)', needs: ['hallAngle', 'hallEllipse', 'hallToothStats'],
    available: () => has('hallAngle', 'hallEllipse', 'hallToothStats'), note: () => (has('hallAngle', 'hallEllipse', 'hallToothStats') ? `d1, d2, ref of one rotor turn, N = ${HALL_DEMO.teeth} teeth, ${HALL_DEMO.samples} samples (closed form, views/hall.js); decoded in the Hall view` : 'needs hallAngle, hallEllipse and hallToothStats, not in this build of pkg/'),
    load: (app) => loadHallDemo(app),
  },
];
