// Progress of fits as the status bar shows it: the fraction done and the time left of one
// axis's fits, from the engine's onProgress events as the compute worker relays them.

// Progress and time left of one axis's fits from the engine's onProgress events (as the
// worker relays them: {method, stage, stages, evaluation, expectedEvaluations,
// maxEvaluations, elapsedSeconds, engine}, method = index of `methods` on this axis). The
// rate of the current stage (seconds per evaluation since the stage began) times the
// evaluations left of its expected count; fits still to come on this axis are assumed to
// take as long as the first one did.
export class AxisProgress {
  // label: what the status bar calls this job ('' for the only one); its events' methods are
  // first, first + 1, …, first + methods − 1 of the comparison. estimate: the engine's
  // estimated seconds of one fit on this axis (estimateCascade), used until the fit's last
  // stage reports
  constructor(label, first, methods, estimate = null) { this.label = label; this.first = first; this.methods = methods; this.estimate = estimate; this.created = performance.now(); this.ev = null; this.stageStart = 0; this.firstMethodSeconds = null; this.done = false; }
  update(event) {
    const ev = { ...event, method: (event.method || 0) - this.first };
    const prev = this.ev;
    if (!prev || prev.method !== ev.method || prev.stage !== ev.stage) {
      // elapsed may count from the fit's start or restart per stage
      this.stageStart = prev && prev.method === ev.method && ev.elapsedSeconds >= prev.elapsedSeconds ? prev.elapsedSeconds : 0;
    }
    if (prev && prev.method !== ev.method && this.firstMethodSeconds === null) this.firstMethodSeconds = prev.elapsedSeconds;
    this.ev = ev;
  }
  fraction() {
    const e = this.ev;
    if (this.done) return 1;
    if (!e) return 0;
    const inStage = e.expectedEvaluations > 0 ? Math.min(1, e.evaluation / e.expectedEvaluations) : 0;
    return Math.min(1, ((e.method || 0) + (e.stage + inStage) / e.stages) / this.methods);
  }
  // null until the last stage of a fit has reported (stage 0 is small and says little).
  secondsLeft() {
    const e = this.ev;
    if (this.done) return 0;
    if (!e || e.stage < e.stages - 1 || !(e.evaluation > 0)) {
      if (!Number.isFinite(this.estimate)) return null;
      return Math.max(0, this.estimate * this.methods - (performance.now() - this.created) / 1000);
    }
    const rate = (e.elapsedSeconds - this.stageStart) / e.evaluation;
    const thisFit = Math.max(0, e.expectedEvaluations - e.evaluation) * rate;
    const later = (this.methods - 1 - (e.method || 0)) * (this.firstMethodSeconds ?? e.elapsedSeconds + thisFit);
    return thisFit + later;
  }
  text() {
    const e = this.ev;
    const who = this.label ? `${this.label}: ` : '';
    if (this.done) return `${who}done`;
    if (!e) return `${who}starting`;
    const left = this.secondsLeft();
    return `${who}${this.methods > 1 ? `fit ${(e.method || 0) + 1}/${this.methods}, ` : ''}stage ${e.stage + 1}/${e.stages}${e.engine ? ` (${e.engine})` : ''}, evaluation ${e.evaluation} of ~${e.expectedEvaluations}${e.maxEvaluations > e.expectedEvaluations ? ` (≤ ${e.maxEvaluations})` : ''}, ${e.elapsedSeconds.toFixed(1)} s${left === null ? '' : `, ≈ ${Math.ceil(left)} s left`}`;
  }
}
