// Built-in demos. Each names the API it needs; one whose API is not in this build of pkg/
// is shown disabled with that reason, never faked.
import { has } from './app.js';
import { demoCsv } from './platform.js';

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
    id: 'cpa', label: '2-DOF CPA (N1 = 6400)', needs: ['simulateCpa', 'cpaPreset'],
    available: () => has('simulateCpa', 'cpaPreset'), note: () => (has('simulateCpa') ? 'simulateCpa + cpaPreset' : 'needs simulateCpa and cpaPreset, not in this build of pkg/'),
    load: () => { throw new Error('the CPA demo needs simulateCpa/cpaPreset (not in this build)'); },
  },
];
