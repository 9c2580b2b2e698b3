/* @ts-self-types="./cascal.d.ts" */

/**
 * A fitted cascade f̂_{1→n} of GP stages (from `fitCascade`, `fitCpa` or `Cascade.fromJSON`).
 */
export class Cascade {
    static __wrap(ptr) {
        const obj = Object.create(Cascade.prototype);
        obj.__wbg_ptr = ptr;
        CascadeFinalization.register(obj, obj.__wbg_ptr, obj);
        return obj;
    }
    __destroy_into_raw() {
        const ptr = this.__wbg_ptr;
        this.__wbg_ptr = 0;
        CascadeFinalization.unregister(this);
        return ptr;
    }
    free() {
        const ptr = this.__destroy_into_raw();
        wasm.__wbg_cascade_free(ptr, 0);
    }
    /**
     * `exportCorrection(cascade, options)` on this cascade (called through the free function).
     * @param {any} options
     * @returns {any}
     */
    __exportCorrection(options) {
        const ret = wasm.cascade___exportCorrection(this.__wbg_ptr, options);
        if (ret[2]) {
            throw takeFromExternrefTable0(ret[1]);
        }
        return takeFromExternrefTable0(ret[0]);
    }
    /**
     * `calibrationReport`'s section of this cascade (called through the free function).
     * @param {any} name
     * @param {any} options
     * @returns {any}
     */
    __reportSection(name, options) {
        const ret = wasm.cascade___reportSection(this.__wbg_ptr, name, options);
        if (ret[2]) {
            throw takeFromExternrefTable0(ret[1]);
        }
        return takeFromExternrefTable0(ret[0]);
    }
    /**
     * Load a cascade file (JSON text or the object `toJSON` returned); each stage is
     * conditioned again, not refitted, so predictions are bit-identical to the saved
     * cascade's. Errors name the field (`field: "cascade"` for a file that is not an object).
     * @param {string | CascadeFile} file
     * @returns {Cascade}
     */
    static fromJSON(file) {
        const ret = wasm.cascade_fromJSON(file);
        if (ret[2]) {
            throw takeFromExternrefTable0(ret[1]);
        }
        return Cascade.__wrap(ret[0]);
    }
    /**
     * The number of stages.
     * @returns {number}
     */
    get nStages() {
        const ret = wasm.cascade_nStages(this.__wbg_ptr);
        return ret >>> 0;
    }
    /**
     * Plan the next measurements on stage `request.stage` (default 0, the first-stage
     * regression) of this cascade: that stage's fitted model, as `GpModel.planCalibration`
     * → `PlanResult`.
     * @param {PlanRequest} request
     * @returns {PlanResult}
     */
    planCalibration(request) {
        const ret = wasm.cascade_planCalibration(this.__wbg_ptr, request);
        if (ret[2]) {
            throw takeFromExternrefTable0(ret[1]);
        }
        return takeFromExternrefTable0(ret[0]);
    }
    /**
     * The calibrated value at first-stage readings `xq` and its honest band: `{mean,
     * variance, parts: {latent, noise, upstream}}` with `variance = latent + noise +
     * upstream` (the 99 % band is mean ± 2.576 √variance); `{cov: true}` adds `cov`, the
     * final stage's latent covariance (row-major M × M).
     * @param {Points} xq
     * @param {PredictOptions} [options]
     * @returns {BandPrediction}
     */
    predict(xq, options) {
        const ret = wasm.cascade_predict(this.__wbg_ptr, xq, isLikeNone(options) ? 0 : addToExternrefTable0(options));
        if (ret[2]) {
            throw takeFromExternrefTable0(ret[1]);
        }
        return takeFromExternrefTable0(ret[0]);
    }
    /**
     * The propagation mode the cascade was fitted with: "full", "literal", "diagonal" or
     * "none".
     * @returns {Propagation}
     */
    get propagation() {
        let deferred1_0;
        let deferred1_1;
        try {
            const ret = wasm.cascade_propagation(this.__wbg_ptr);
            deferred1_0 = ret[0];
            deferred1_1 = ret[1];
            return getStringFromWasm0(ret[0], ret[1]);
        } finally {
            wasm.__wbindgen_free(deferred1_0, deferred1_1, 1);
        }
    }
    /**
     * Per stage: engine and why, rows, seconds, LML, σ², kernel, propagated rank, warnings,
     * optimiser starts, cross-validation.
     * @returns {CascadeReport}
     */
    report() {
        const ret = wasm.cascade_report(this.__wbg_ptr);
        if (ret[2]) {
            throw takeFromExternrefTable0(ret[1]);
        }
        return takeFromExternrefTable0(ret[0]);
    }
    /**
     * Stage `k` as a `GpModel` (0 = the first-stage regression).
     * @param {number} k
     * @returns {GpModel}
     */
    stage(k) {
        const ret = wasm.cascade_stage(this.__wbg_ptr, k);
        if (ret[2]) {
            throw takeFromExternrefTable0(ret[1]);
        }
        return GpModel.__wrap(ret[0]);
    }
    /**
     * The cascade file (`cascal.cascade`: every stage's model file and reference readings)
     * as a plain object (`JSON.stringify(cascade)` writes it).
     * @returns {CascadeFile}
     */
    toJSON() {
        const ret = wasm.cascade_toJSON(this.__wbg_ptr);
        if (ret[2]) {
            throw takeFromExternrefTable0(ret[1]);
        }
        return takeFromExternrefTable0(ret[0]);
    }
    /**
     * The PSD of this cascade's honest band along the evenly spaced `grid` (first-stage
     * readings; a multi-dimensional path needs `options.dx`): Σ = the final stage's latent
     * predictive covariance (`predict(grid, {cov: true}).cov`) + diag(`parts.upstream`) (only
     * the upstream variances are available, so that part enters white; it is zero in
     * "full"/"literal" propagation, where the latent covariance carries it) + `parts.noise`·I
     * unless `includeNoise` is false → `{freq, psd, totalPower, ...}`.
     * @param {Points} grid
     * @param {UncertaintyPsdOptions} [options]
     * @returns {UncertaintyPsdResult}
     */
    uncertaintyPsd(grid, options) {
        const ret = wasm.cascade_uncertaintyPsd(this.__wbg_ptr, grid, isLikeNone(options) ? 0 : addToExternrefTable0(options));
        if (ret[2]) {
            throw takeFromExternrefTable0(ret[1]);
        }
        return takeFromExternrefTable0(ret[0]);
    }
}
if (Symbol.dispose) Cascade.prototype[Symbol.dispose] = Cascade.prototype.free;

/**
 * The 2-D periodic bilinear lookup-table cascade (Alternative 2) for one CPA axis, from
 * `fitCpaLookup` or `CpaLookup.fromJSON`; rows in grid order (φ_z outer) as `simulateCpa`
 * returns them. Tables carry no uncertainty: `predict` gives `variance: null`.
 */
export class CpaLookup {
    static __wrap(ptr) {
        const obj = Object.create(CpaLookup.prototype);
        obj.__wbg_ptr = ptr;
        CpaLookupFinalization.register(obj, obj.__wbg_ptr, obj);
        return obj;
    }
    __destroy_into_raw() {
        const ptr = this.__wbg_ptr;
        this.__wbg_ptr = 0;
        CpaLookupFinalization.unregister(this);
        return ptr;
    }
    free() {
        const ptr = this.__destroy_into_raw();
        wasm.__wbg_cpalookup_free(ptr, 0);
    }
    /**
     * Load a model file (JSON text or the object `toJSON` returned); predictions are
     * bit-identical to the saved tables'.
     * @param {string | CpaLookupFile} file
     * @returns {CpaLookup}
     */
    static fromJSON(file) {
        const ret = wasm.cpalookup_fromJSON(file);
        if (ret[2]) {
            throw takeFromExternrefTable0(ret[1]);
        }
        return CpaLookup.__wrap(ret[0]);
    }
    /**
     * Calibrated angle at CPA readings `xq` (2 columns φ_z, φ_x): `{mean, variance: null}`
     * (a lookup table has no predictive variance).
     * @param {Points} xq
     * @returns {LookupPrediction}
     */
    predict(xq) {
        const ret = wasm.cpalookup_predict(this.__wbg_ptr, xq);
        if (ret[2]) {
            throw takeFromExternrefTable0(ret[1]);
        }
        return takeFromExternrefTable0(ret[0]);
    }
    /**
     * The model file (`cascal.cpa-lookup`) as a plain object; `JSON.stringify(lookup)`
     * writes it.
     * @returns {CpaLookupFile}
     */
    toJSON() {
        const ret = wasm.cpalookup_toJSON(this.__wbg_ptr);
        if (ret[2]) {
            throw takeFromExternrefTable0(ret[1]);
        }
        return takeFromExternrefTable0(ret[0]);
    }
}
if (Symbol.dispose) CpaLookup.prototype[Symbol.dispose] = CpaLookup.prototype.free;

/**
 * A fitted Gaussian-process model (from `fitGp`, `Cascade.stage(k)` or `GpModel.fromJSON`).
 */
export class GpModel {
    static __wrap(ptr) {
        const obj = Object.create(GpModel.prototype);
        obj.__wbg_ptr = ptr;
        GpModelFinalization.register(obj, obj.__wbg_ptr, obj);
        return obj;
    }
    __destroy_into_raw() {
        const ptr = this.__wbg_ptr;
        this.__wbg_ptr = 0;
        GpModelFinalization.unregister(this);
        return ptr;
    }
    free() {
        const ptr = this.__destroy_into_raw();
        wasm.__wbg_gpmodel_free(ptr, 0);
    }
    /**
     * `exportCorrection(model, options)` on this model (called through the free function).
     * @param {any} options
     * @returns {any}
     */
    __exportCorrection(options) {
        const ret = wasm.gpmodel___exportCorrection(this.__wbg_ptr, options);
        if (ret[2]) {
            throw takeFromExternrefTable0(ret[1]);
        }
        return takeFromExternrefTable0(ret[0]);
    }
    /**
     * `calibrationReport`'s section of this model (called through the free function).
     * @param {any} name
     * @param {any} options
     * @returns {any}
     */
    __reportSection(name, options) {
        const ret = wasm.gpmodel___reportSection(this.__wbg_ptr, name, options);
        if (ret[2]) {
            throw takeFromExternrefTable0(ret[1]);
        }
        return takeFromExternrefTable0(ret[0]);
    }
    /**
     * The same model at another of its fit's distinct optima (`report().optimizer.optima`,
     * best first): `index` 0 is the best, which a fit returns. The data, mean, likelihood
     * and engine stay; the kernel and noise take that optimum's hyperparameters, without
     * optimising. `report().optimum` says which one a model is at.
     * @param {number} index
     * @returns {GpModel}
     */
    atOptimum(index) {
        const ret = wasm.gpmodel_atOptimum(this.__wbg_ptr, index);
        if (ret[2]) {
            throw takeFromExternrefTable0(ret[1]);
        }
        return GpModel.__wrap(ret[0]);
    }
    /**
     * k-fold cross-validation at the fitted hyperparameters (no refit per fold):
     * `{folds, seed, block, rms, foldRms, coverage90, coverage99, bandScale}`. Rows are
     * shuffled into folds by `seed` (default 0), or, with `block`, dealt in runs of `block`
     * consecutive rows (blocked folds: neighbours along the sweep are held out together).
     * @param {number} folds
     * @param {number} [seed]
     * @param {number} [block]
     * @returns {CrossValidation}
     */
    crossValidate(folds, seed, block) {
        const ret = wasm.gpmodel_crossValidate(this.__wbg_ptr, folds, isLikeNone(seed) ? 0 : addToExternrefTable0(seed), isLikeNone(block) ? 0 : addToExternrefTable0(block));
        if (ret[2]) {
            throw takeFromExternrefTable0(ret[1]);
        }
        return takeFromExternrefTable0(ret[0]);
    }
    /**
     * The engine that fitted the model: "dense", "fourier" or "statespace".
     * @returns {"dense" | "fourier" | "statespace"}
     */
    get engine() {
        let deferred1_0;
        let deferred1_1;
        try {
            const ret = wasm.gpmodel_engine(this.__wbg_ptr);
            deferred1_0 = ret[0];
            deferred1_1 = ret[1];
            return getStringFromWasm0(ret[0], ret[1]);
        } finally {
            wasm.__wbindgen_free(deferred1_0, deferred1_1, 1);
        }
    }
    /**
     * The same as `fitGp(request)`, kept so that code written against the interface's
     * `GpModel.fit` keeps working; new code calls `fitGp`.
     *
     * @deprecated Use `fitGp(request)`: every fit in cascal is a free function.
     * @param {FitRequest} request
     * @returns {GpModel}
     */
    static fit(request) {
        const ret = wasm.gpmodel_fit(request);
        if (ret[2]) {
            throw takeFromExternrefTable0(ret[1]);
        }
        return GpModel.__wrap(ret[0]);
    }
    /**
     * Load a model file (JSON text or the object `toJSON` returned; `cascal.gp`, and the
     * older `cascal.structured-gp` files). Errors name the field (`field: "model"` for a
     * file that is not an object or not JSON).
     * @param {string | GpModelFile} model
     * @returns {GpModel}
     */
    static fromJSON(model) {
        const ret = wasm.gpmodel_fromJSON(model);
        if (ret[2]) {
            throw takeFromExternrefTable0(ret[1]);
        }
        return GpModel.__wrap(ret[0]);
    }
    /**
     * Absolute jitter added to the training covariance's diagonal.
     * @returns {number}
     */
    jitter() {
        const ret = wasm.gpmodel_jitter(this.__wbg_ptr);
        return ret;
    }
    /**
     * The kernel spec with fitted values.
     * @returns {KernelSpec}
     */
    kernel() {
        const ret = wasm.gpmodel_kernel(this.__wbg_ptr);
        if (ret[2]) {
            throw takeFromExternrefTable0(ret[1]);
        }
        return takeFromExternrefTable0(ret[0]);
    }
    /**
     * The log marginal likelihood log p(y | X, θ) at the fitted hyperparameters.
     * @returns {number}
     */
    logMarginalLikelihood() {
        const ret = wasm.gpmodel_logMarginalLikelihood(this.__wbg_ptr);
        return ret;
    }
    /**
     * The mean function spec.
     * @returns {MeanSpec}
     */
    mean() {
        const ret = wasm.gpmodel_mean(this.__wbg_ptr);
        if (ret[2]) {
            throw takeFromExternrefTable0(ret[1]);
        }
        return takeFromExternrefTable0(ret[0]);
    }
    /**
     * The noise spec with fitted values.
     * @returns {NoiseSpec}
     */
    noise() {
        const ret = wasm.gpmodel_noise(this.__wbg_ptr);
        if (ret[2]) {
            throw takeFromExternrefTable0(ret[1]);
        }
        return takeFromExternrefTable0(ret[0]);
    }
    /**
     * Plan the next measurements on this fitted model (its kernel with the fitted
     * hyperparameters, its σ² for the added points, its training inputs as the existing
     * design): `{candidates, metric, maxPoints, target?, strategy?, seed?, engine?}` →
     * `PlanResult` (as `planCalibration(request, model)`).
     * @param {PlanRequest} request
     * @returns {PlanResult}
     */
    planCalibration(request) {
        const ret = wasm.gpmodel_planCalibration(this.__wbg_ptr, request);
        if (ret[2]) {
            throw takeFromExternrefTable0(ret[1]);
        }
        return takeFromExternrefTable0(ret[0]);
    }
    /**
     * Predictive mean and latent variance at `xq`: `{mean, variance}` (Float64Arrays, one
     * value per row); `{cov: true}` adds `cov`, the row-major M × M covariance.
     * @param {Points} xq
     * @param {PredictOptions} [options]
     * @returns {Prediction}
     */
    predict(xq, options) {
        const ret = wasm.gpmodel_predict(this.__wbg_ptr, xq, isLikeNone(options) ? 0 : addToExternrefTable0(options));
        if (ret[2]) {
            throw takeFromExternrefTable0(ret[1]);
        }
        return takeFromExternrefTable0(ret[0]);
    }
    /**
     * Engine (name, requested, reason, features, cost estimate), jitter used, final log
     * marginal likelihood, optimiser starts and warnings.
     * @returns {FitReport}
     */
    report() {
        const ret = wasm.gpmodel_report(this.__wbg_ptr);
        if (ret[2]) {
            throw takeFromExternrefTable0(ret[1]);
        }
        return takeFromExternrefTable0(ret[0]);
    }
    /**
     * `n` posterior samples of the latent function at `xq` (row-major n × M Float64Array)
     * from a generator seeded with `seed`.
     * @param {Points} xq
     * @param {number} n
     * @param {number} seed
     * @returns {Float64Array}
     */
    sample(xq, n, seed) {
        const ret = wasm.gpmodel_sample(this.__wbg_ptr, xq, n, seed);
        if (ret[2]) {
            throw takeFromExternrefTable0(ret[1]);
        }
        return takeFromExternrefTable0(ret[0]);
    }
    /**
     * The model file (`cascal.gp`) as a plain object (so `JSON.stringify(model)` writes it).
     * @returns {GpModelFile}
     */
    toJSON() {
        const ret = wasm.gpmodel_toJSON(this.__wbg_ptr);
        if (ret[2]) {
            throw takeFromExternrefTable0(ret[1]);
        }
        return takeFromExternrefTable0(ret[0]);
    }
    /**
     * The PSD of this model's modelling uncertainty on the evenly spaced `grid` (Algorithm 2
     * with `method: "montecarlo"`, or its exact expectation, the default): Σ = predictive
     * covariance (+ σn²I unless `includeNoise` is false) → `{freq, psd, totalPower, ...}`.
     * @param {Points} grid
     * @param {UncertaintyPsdOptions} [options]
     * @returns {UncertaintyPsdResult}
     */
    uncertaintyPsd(grid, options) {
        const ret = wasm.gpmodel_uncertaintyPsd(this.__wbg_ptr, grid, isLikeNone(options) ? 0 : addToExternrefTable0(options));
        if (ret[2]) {
            throw takeFromExternrefTable0(ret[1]);
        }
        return takeFromExternrefTable0(ret[0]);
    }
}
if (Symbol.dispose) GpModel.prototype[Symbol.dispose] = GpModel.prototype.free;

/**
 * A cascade of 1-D lookup tables (Alternative 2 of thesis §2.5.1), from `fitLookupCascade` or
 * `LookupCascade.fromJSON`. Tables carry no uncertainty: `predict` gives `variance: null`.
 */
export class LookupCascade {
    static __wrap(ptr) {
        const obj = Object.create(LookupCascade.prototype);
        obj.__wbg_ptr = ptr;
        LookupCascadeFinalization.register(obj, obj.__wbg_ptr, obj);
        return obj;
    }
    __destroy_into_raw() {
        const ptr = this.__wbg_ptr;
        this.__wbg_ptr = 0;
        LookupCascadeFinalization.unregister(this);
        return ptr;
    }
    free() {
        const ptr = this.__destroy_into_raw();
        wasm.__wbg_lookupcascade_free(ptr, 0);
    }
    /**
     * Load a model file (JSON text or the object `toJSON` returned); predictions are
     * bit-identical to the saved cascade's.
     * @param {string | LookupCascadeFile} file
     * @returns {LookupCascade}
     */
    static fromJSON(file) {
        const ret = wasm.lookupcascade_fromJSON(file);
        if (ret[2]) {
            throw takeFromExternrefTable0(ret[1]);
        }
        return LookupCascade.__wrap(ret[0]);
    }
    /**
     * The calibrated value at first-stage readings `xq` (1-D): `{mean, variance: null}`
     * (a lookup table has no predictive variance).
     * @param {number[] | Float64Array} xq
     * @returns {LookupPrediction}
     */
    predict(xq) {
        const ret = wasm.lookupcascade_predict(this.__wbg_ptr, xq);
        if (ret[2]) {
            throw takeFromExternrefTable0(ret[1]);
        }
        return takeFromExternrefTable0(ret[0]);
    }
    /**
     * The model file (`cascal.lookup-cascade`) as a plain object; `JSON.stringify(lookup)`
     * writes it.
     * @returns {LookupCascadeFile}
     */
    toJSON() {
        const ret = wasm.lookupcascade_toJSON(this.__wbg_ptr);
        if (ret[2]) {
            throw takeFromExternrefTable0(ret[1]);
        }
        return takeFromExternrefTable0(ret[0]);
    }
}
if (Symbol.dispose) LookupCascade.prototype[Symbol.dispose] = LookupCascade.prototype.free;

/**
 * A fitted inverse optical kinematic model F̂(φ) (GP or OLS), from `fitOpsInverse` or
 * `OpsInverse.fromJSON`.
 */
export class OpsInverse {
    static __wrap(ptr) {
        const obj = Object.create(OpsInverse.prototype);
        obj.__wbg_ptr = ptr;
        OpsInverseFinalization.register(obj, obj.__wbg_ptr, obj);
        return obj;
    }
    __destroy_into_raw() {
        const ptr = this.__wbg_ptr;
        this.__wbg_ptr = 0;
        OpsInverseFinalization.unregister(this);
        return ptr;
    }
    free() {
        const ptr = this.__destroy_into_raw();
        wasm.__wbg_opsinverse_free(ptr, 0);
    }
    /**
     * Relative RMS error of Δθ̂ on held-out data, split at |cos φx| = `threshold` (default
     * 0.3) into well-conditioned and near-singular rows.
     * @param {AlignmentData} heldout
     * @param {number | null} [threshold]
     * @returns {InverseAccuracy}
     */
    accuracy(heldout, threshold) {
        const ret = wasm.opsinverse_accuracy(this.__wbg_ptr, heldout, !isLikeNone(threshold), isLikeNone(threshold) ? 0 : threshold);
        if (ret[2]) {
            throw takeFromExternrefTable0(ret[1]);
        }
        return takeFromExternrefTable0(ret[0]);
    }
    /**
     * Hyperparameters (GP: `{type: "gp", target, kernel, noise, logMarginalLikelihood,
     * units}`, one entry per output) or coefficients (OLS: `{type: "ols", order, target, rank,
     * coefficients}`).
     * @returns {OpsInverseDescription}
     */
    describe() {
        const ret = wasm.opsinverse_describe(this.__wbg_ptr);
        if (ret[2]) {
            throw takeFromExternrefTable0(ret[1]);
        }
        return takeFromExternrefTable0(ret[0]);
    }
    /**
     * Fit time in milliseconds (0 for a model loaded with `fromJSON`: no fit ran).
     * @returns {number}
     */
    get fitTimeMs() {
        const ret = wasm.opsinverse_fitTimeMs(this.__wbg_ptr);
        return ret;
    }
    /**
     * Load a model file (JSON text or the object `toJSON` returned). The GP models are
     * conditioned again, not refitted, so F̂ and Δθ̂ are bit-identical to the saved model's.
     * Errors name the field (`field: "inverse"` for a file that is not an object).
     * @param {string | OpsInverseFile} file
     * @returns {OpsInverse}
     */
    static fromJSON(file) {
        const ret = wasm.opsinverse_fromJSON(file);
        if (ret[2]) {
            throw takeFromExternrefTable0(ret[1]);
        }
        return OpsInverse.__wrap(ret[0]);
    }
    /**
     * F̂(φ) = [[f11, f12], [f21, f22]] in rad/m at `phi = [φz, φx]`.
     * @param {[number, number]} phi
     * @returns {[[number, number], [number, number]]}
     */
    matrix(phi) {
        const ret = wasm.opsinverse_matrix(this.__wbg_ptr, phi);
        if (ret[2]) {
            throw takeFromExternrefTable0(ret[1]);
        }
        return takeFromExternrefTable0(ret[0]);
    }
    /**
     * Δθ̂ = F̂(φ)·reading for every row of `data` (only phiZ, phiX, xOps, yOps are used;
     * dtheta* may be zeros) → `{mean, variance}`: `mean` is 2-column Points `{data, dims: 2}`
     * (rows Δθ̂_z, Δθ̂_x in rad); `variance` the same shape in rad² for the GP inverse with
     * target "inverse" (its latent variance), `null` for OLS and target "gain" (no band).
     * @param {AlignmentData} data
     * @returns {InversePrediction}
     */
    predict(data) {
        const ret = wasm.opsinverse_predict(this.__wbg_ptr, data);
        if (ret[2]) {
            throw takeFromExternrefTable0(ret[1]);
        }
        return takeFromExternrefTable0(ret[0]);
    }
    /**
     * Closed-loop alignment (PTB master, CPA slave) driven by this F̂: the PTB follows
     * `spec.trajectory`, the CPA is steered by Δθ̂ from the OPS readings → `ClosedLoopRun`.
     * @param {OpsGeometry} geometry
     * @param {ClosedLoopSpec} spec
     * @returns {ClosedLoopRun}
     */
    simulateClosedLoop(geometry, spec) {
        const ret = wasm.opsinverse_simulateClosedLoop(this.__wbg_ptr, geometry, spec);
        if (ret[2]) {
            throw takeFromExternrefTable0(ret[1]);
        }
        return takeFromExternrefTable0(ret[0]);
    }
    /**
     * The model file (`cascal.ops-inverse`) as a plain object; `JSON.stringify(inverse)`
     * writes it.
     * @returns {OpsInverseFile}
     */
    toJSON() {
        const ret = wasm.opsinverse_toJSON(this.__wbg_ptr);
        if (ret[2]) {
            throw takeFromExternrefTable0(ret[1]);
        }
        return takeFromExternrefTable0(ret[0]);
    }
}
if (Symbol.dispose) OpsInverse.prototype[Symbol.dispose] = OpsInverse.prototype.free;

/**
 * A calibration of bidirectional sweeps ([`calibrate_sweeps`]).
 */
export class SweepCalibration {
    static __wrap(ptr) {
        const obj = Object.create(SweepCalibration.prototype);
        obj.__wbg_ptr = ptr;
        SweepCalibrationFinalization.register(obj, obj.__wbg_ptr, obj);
        return obj;
    }
    __destroy_into_raw() {
        const ptr = this.__wbg_ptr;
        this.__wbg_ptr = 0;
        SweepCalibrationFinalization.unregister(this);
        return ptr;
    }
    free() {
        const ptr = this.__destroy_into_raw();
        wasm.__wbg_sweepcalibration_free(ptr, 0);
    }
    /**
     * The map fitted for `direction` (+1 or −1; the one map when pooled or with the
     * direction as an input, whose inputs are then (reading, direction)).
     * @param {number} direction
     * @returns {GpModel}
     */
    model(direction) {
        const ret = wasm.sweepcalibration_model(this.__wbg_ptr, direction);
        return GpModel.__wrap(ret);
    }
    /**
     * The calibrated positions at `sensor` readings taken moving in `direction` (+1, −1, or
     * 0 when unknown: the mean of both directions, the variance widened by half their
     * difference squared) → `{mean, variance}` (latent, the calibrated band). Both lists are
     * read here, so a missing or malformed one is an `Error` naming it.
     * @param {number[] | Float64Array} sensor
     * @param {number[] | Float64Array} direction
     * @returns {{ mean: Float64Array; variance: Float64Array }}
     */
    predict(sensor, direction) {
        const ret = wasm.sweepcalibration_predict(this.__wbg_ptr, sensor, direction);
        if (ret[2]) {
            throw takeFromExternrefTable0(ret[1]);
        }
        return takeFromExternrefTable0(ret[0]);
    }
    /**
     * What was found, tried and chosen (`labels` as an Int8Array).
     * @returns {SweepCalibrationReport}
     */
    report() {
        const ret = wasm.sweepcalibration_report(this.__wbg_ptr);
        if (ret[2]) {
            throw takeFromExternrefTable0(ret[1]);
        }
        return takeFromExternrefTable0(ret[0]);
    }
}
if (Symbol.dispose) SweepCalibration.prototype[Symbol.dispose] = SweepCalibration.prototype.free;

/**
 * The direction of travel, sweeps and standstills of a record, and with `sensor` the
 * ISO 230-2 figures of e = sensor − reference at target positions: `{reference, sensor?,
 * velocity?, time?, targets?, grid?, minCoverage?, deadBand?, deadBandFraction?, minSweep?,
 * minStandstill?}` → `{labels, sweeps, standstills, detection, iso230, warnings}`. Throws
 * an `Error` naming the field (`reference[3]` not finite, `velocity` of another length,
 * `time[5]` not increasing, `targets[1]` outside the range the sweeps cover, …).
 * @param {SweepsRequest} request
 * @returns {SweepAnalysis}
 */
export function analyzeSweeps(request) {
    const ret = wasm.analyzeSweeps(request);
    if (ret[2]) {
        throw takeFromExternrefTable0(ret[1]);
    }
    return takeFromExternrefTable0(ret[0]);
}

/**
 * Calibrate a record of sweeps: directions found, samples at rest or turning left out, the
 * sensor → reference map fitted pooled, per direction and with the direction as an input,
 * and the lowest blocked-CV RMS kept: `{reference, sensor, velocity?, time?, fit?,
 * directionModel?, ...analyzeSweeps options}` → `SweepCalibration`. Throws an `Error`
 * naming the field.
 * @param {CalibrateSweepsRequest} request
 * @returns {SweepCalibration}
 */
export function calibrateSweeps(request) {
    const ret = wasm.calibrateSweeps(request);
    if (ret[2]) {
        throw takeFromExternrefTable0(ret[1]);
    }
    return SweepCalibration.__wrap(ret[0]);
}

/**
 * The calibration report (see the crate's `report` module): one self-contained HTML file
 * (inline CSS and SVG figures, no scripts) with the input files and their SHA-256, per
 * model or cascade its stages, fitted hyperparameters (at-bound flagged), residuals, η̂ with
 * its 99 % band, cross-validation, uncertainty PSD and deployable correction, the caller's
 * validation results, the error budget with its verdict, cascal's version and the date →
 * `{html, report}` (`report`: the numbers, figures left out).
 * @param {CalibrationReportRequest} request
 * @returns {CalibrationReport}
 */
export function calibrationReport(request) {
    const ret = wasm.calibrationReport(request);
    if (ret[2]) {
        throw takeFromExternrefTable0(ret[1]);
    }
    return takeFromExternrefTable0(ret[0]);
}

/**
 * The recommended stage specs for calibrating one CPA axis, `{teeth?: 4, axis: 0 | 1,
 * form?: "sum" | "product", referenceNoiseVariance?: 1e-6}` → `{stages: [stage0, stage1],
 * propagation}` where each stage is `{kernel, mean, noise, optimize?, engine?, fourier?}`;
 * add `input` / `target` (stage 0) and `input` / `reference` (stage 1) and pass it to
 * `fitCascade`.
 * @param {CpaPresetOptions} options
 * @returns {CpaPreset}
 */
export function cpaPreset(options) {
    const ret = wasm.cpaPreset(options);
    if (ret[2]) {
        throw takeFromExternrefTable0(ret[1]);
    }
    return takeFromExternrefTable0(ret[0]);
}

/**
 * Cumulative power of a PSD (low → high frequency) → `{freq, cumulative, total, rms,
 * sigma1, sigma2, sigma3, rule}`; `rule` "bins" (default: Σ psd·Δf) or "trapezoid".
 * @param {number[] | Float64Array} freq
 * @param {number[] | Float64Array} psd
 * @param {{rule?: "bins" | "trapezoid"}} [options]
 * @returns {CumulativePowerResult}
 */
export function cumulativePower(freq, psd, options) {
    const ret = wasm.cumulativePower(freq, psd, isLikeNone(options) ? 0 : addToExternrefTable0(options));
    if (ret[2]) {
        throw takeFromExternrefTable0(ret[1]);
    }
    return takeFromExternrefTable0(ret[0]);
}

/**
 * Dynamic error budget (Procedure 2, eq. 3.1–3.3) of a feedback loop: `{freq, plant,
 * controller, sources: [{name, at, psd}]}` → the sensitivities, each source's contribution
 * to the total error e_t (split into performance e_p and knowledge e_k), totals, cumulative
 * power and the ranking. A source PSD is a list on `freq`, `{freq, psd}`, `{white}` or
 * `{kernel, speed}`. With `requirement: {rms | variance | psdMask: {freq, psd}, band?}`
 * (Procedure 2 step 4) the result's `requirement` is the verdict `{pass, unit, required,
 * achieved, margin, worstFrequency, allowedVariance, band, sources: [{name, share,
 * shrink}]}` (null without one).
 * @param {BudgetSpec} spec
 * @returns {BudgetResult}
 */
export function errorBudget(spec) {
    const ret = wasm.errorBudget(spec);
    if (ret[2]) {
        throw takeFromExternrefTable0(ret[1]);
    }
    return takeFromExternrefTable0(ret[0]);
}

/**
 * Which engine each stage of a `fitCascade` request would run on, the memory it needs and the cost
 * model's time, without fitting: `{ok, stages: [{engine, reason, rows, bytes, withinBudget,
 * estimatedSeconds, message?}]}` (`message`: why a stage cannot run and what to change).
 * @param {CascadeRequest} request
 * @returns {CascadeEstimate}
 */
export function estimateCascade(request) {
    const ret = wasm.estimateCascade(request);
    if (ret[2]) {
        throw takeFromExternrefTable0(ret[1]);
    }
    return takeFromExternrefTable0(ret[0]);
}

/**
 * A deployable correction of a fitted `GpModel` or `Cascade` (its final stage's mean, thesis
 * eq. 2.35): a trigonometric polynomial (periodic kernels, reproducing the mean to 1e-12 of
 * its range) or a lookup table at a chosen resolution or worst-case deviation, with the
 * measured deviation and the 99 % band's largest half-width → `{correction, json, csv, c}`.
 * @param {GpModel | Cascade} source
 * @param {ExportCorrectionOptions} [options]
 * @returns {ExportedCorrection}
 */
export function exportCorrection(source, options) {
    const ret = wasm.exportCorrection(source, isLikeNone(options) ? 0 : addToExternrefTable0(options));
    if (ret[2]) {
        throw takeFromExternrefTable0(ret[1]);
    }
    return takeFromExternrefTable0(ret[0]);
}

/**
 * Fit a cascade `{stages, propagation?, optimize?, warmStart?, jitter?, engine?, fourier?,
 * cvFolds?, onProgress?}` → `Cascade`. Stage 0 is `{input, target}` (the first-stage
 * regression), each later stage `{input, reference}` (readings of the sensor above, passed
 * through the cascade so far); per-stage `kernel`, `mean`, `noise`, `optimize`, `engine`,
 * `fourier` override the request's. `propagation` ("full" by default, "literal", "diagonal",
 * "none") says how stage k's uncertainty enters stage k+1. `onProgress(event)` is called
 * after every likelihood evaluation (an exception it throws is rethrown). Errors name the
 * field (`stages[1].reference`, ...).
 * @param {CascadeRequest} request
 * @returns {Cascade}
 */
export function fitCascade(request) {
    const ret = wasm.fitCascade(request);
    if (ret[2]) {
        throw takeFromExternrefTable0(ret[1]);
    }
    return Cascade.__wrap(ret[0]);
}

/**
 * Run part of a cascade fit's optimisations (its stages' optimiser starts), as `fitGpStarts`
 * does for one GP: `batches[i]` (`{run, done?}`) limits the fit's i-th optimisation (stage
 * by stage; an empty batch past the list) → `{optimization, planned, used, agree, reports,
 * cascade?}`. An optimisation whose `done` reports decide it finishes from them and the fit
 * goes on; the first that is not decided runs only its batch's `run` (`reports`, in that
 * order) and the fit stops there (`optimization` names it). When every optimisation is
 * decided, `cascade` is the finished fit — identical to `fitCascade(request)`. The Node entry's
 * `fitCascade` runs each stage's starts on worker threads this way, and so does the page.
 * `onProgress` is called after every likelihood evaluation of this call.
 * @param {CascadeRequest} request
 * @param {StartBatch[]} batches
 * @returns {CascadeBatchResult}
 */
export function fitCascadeStarts(request, batches) {
    const ret = wasm.fitCascadeStarts(request, batches);
    if (ret[2]) {
        throw takeFromExternrefTable0(ret[1]);
    }
    return takeFromExternrefTable0(ret[0]);
}

/**
 * Fit one CPA axis, `{stage0: {input, target}, stage1: {input, reference}, axis, teeth?,
 * form?, propagation?, optimize?, cvFolds?, referenceNoiseVariance?, onProgress?}` →
 * `Cascade`: the `cpaPreset` stages with these readings through `fitCascade` (stage 0: PTB
 * readings → the theodolite's for `axis`; stage 1: CPA readings → PTB readings).
 * @param {CpaRequest} request
 * @returns {Cascade}
 */
export function fitCpa(request) {
    const ret = wasm.fitCpa(request);
    if (ret[2]) {
        throw takeFromExternrefTable0(ret[1]);
    }
    return Cascade.__wrap(ret[0]);
}

/**
 * Fit the two periodic tables of one CPA axis from `{stage0: {input, target}, stage1:
 * {input, reference}, axis}` (the data of `fitCpa`, on full grids: stage 0 PTB readings →
 * the theodolite's for `axis`, stage 1 CPA readings → PTB readings) → `CpaLookup`.
 * @param {CpaLookupRequest} request
 * @returns {CpaLookup}
 */
export function fitCpaLookup(request) {
    const ret = wasm.fitCpaLookup(request);
    if (ret[2]) {
        throw takeFromExternrefTable0(ret[1]);
    }
    return CpaLookup.__wrap(ret[0]);
}

/**
 * Fit a Gaussian process to `{x, y, kernel, mean?, noise?, optimize?, jitter?, engine?,
 * fourier?}` → `GpModel`. `optimize` (`{restarts?, maxIter?, seed?}`, or `false` to keep the
 * given hyperparameters) maximises the log marginal likelihood; `engine` is "auto" (default:
 * exact for the kernel, cheapest for N), "dense", "fourier" (the structured low-rank
 * engine, for periodic and constant kernels; it replaces the former `StructuredGp`) or
 * "statespace" (Kalman filtering, for 1-D Matérn-family kernels). Throws
 * an `Error` whose `kind`/`field` name the bad field (`invalidField`, `shapeMismatch`,
 * `tooLarge`, `notPositiveDefinite`, `numerical`).
 * @param {FitRequest} request
 * @returns {GpModel}
 */
export function fitGp(request) {
    const ret = wasm.fitGp(request);
    if (ret[2]) {
        throw takeFromExternrefTable0(ret[1]);
    }
    return GpModel.__wrap(ret[0]);
}

/**
 * Run part of a fit's optimisation: the planned starts `batch.run` (0 is the initial
 * hyperparameters, then the seeded restarts, in the order a serial fit makes them), given the
 * reports `batch.done` of starts 0, 1, … made so far →
 * `{planned, used, agree, reports, model?}`. When `done` already decides the optimisation
 * (all starts of a fixed count, or the prefix at which "auto" restarts stop), nothing is run,
 * `used` says how many of `done` count and `model` is the finished fit — identical to
 * `fitGp(request)`. A fit whose starts run on a subset (`optimize.subsample`)
 * optimises twice, the subset's starts and then their refinement on all rows: `batch` is
 * then an array, one batch per optimisation (as for `fitCascadeStarts`; `optimization` in the
 * result names the one that ran). The building block of `fitGp`'s `threads` option: each
 * thread runs its own starts, and the merge does not depend on which thread ran which.
 * @param {FitRequest} request
 * @param {StartBatch | StartBatch[]} batch
 * @returns {StartBatchResult}
 */
export function fitGpStarts(request, batch) {
    const ret = wasm.fitGpStarts(request, batch);
    if (ret[2]) {
        throw takeFromExternrefTable0(ret[1]);
    }
    return takeFromExternrefTable0(ret[0]);
}

/**
 * Fit a lookup-table cascade `{stages: [{input, target}, {input, reference}, ...],
 * interpolation?: "cubic" | "linear"}` → `LookupCascade` (1-D inputs; each stage's table maps
 * its readings to the values of the stage above, cubic by default). Errors name the field
 * (`stages[0].target`, ...).
 * @param {LookupRequest} request
 * @returns {LookupCascade}
 */
export function fitLookupCascade(request) {
    const ret = wasm.fitLookupCascade(request);
    if (ret[2]) {
        throw takeFromExternrefTable0(ret[1]);
    }
    return LookupCascade.__wrap(ret[0]);
}

/**
 * Fit the inverse kinematic model F̂ to alignment data → `OpsInverse`. Options: `method`
 * "gp" (thesis eq. 4.18–4.20) or "ols" (truncated Fourier basis of `order` [M, N]),
 * `target` "gain" (default: G's entries, inverted), "inverse" (F's entries, Δθ on readings)
 * or "inverseOverCos" (OLS only), `order` (OLS, default [3, 3]), `optimize` and
 * `noiseVariance` (GP, mrad²).
 * @param {AlignmentData} data
 * @param {OpsInverseOptions} options
 * @returns {OpsInverse}
 */
export function fitOpsInverse(data, options) {
    const ret = wasm.fitOpsInverse(data, options);
    if (ret[2]) {
        throw takeFromExternrefTable0(ret[1]);
    }
    return OpsInverse.__wrap(ret[0]);
}

/**
 * det G_opt over the grid φz × φx (`{phiZ, phiX}`: angle lists, or counts n for 2πk/n) →
 * `{det, phiZ, phiX, failures}`, `det` row-major with φz outer.
 * @param {OpsGeometry} geometry
 * @param {DeterminantGrid} grid
 * @returns {DeterminantMap}
 */
export function gainDeterminantMap(geometry, grid) {
    const ret = wasm.gainDeterminantMap(geometry, grid);
    if (ret[2]) {
        throw takeFromExternrefTable0(ret[1]);
    }
    return takeFromExternrefTable0(ret[0]);
}

/**
 * Unwrapped rotor angle φ = unwrap(atan2(d1, d2))/teeth (eq. C.2–C.3);
 * `{correct: true}` first removes the fitted channel offsets, amplitudes and phase error.
 * @param {number[] | Float64Array} d1
 * @param {number[] | Float64Array} d2
 * @param {number} teeth
 * @param {{correct?: boolean}} [options]
 * @returns {Float64Array}
 */
export function hallAngle(d1, d2, teeth, options) {
    const val1 = +teeth;
    const ret = wasm.hallAngle(d1, d2, val1, isLikeNone(options) ? 0 : addToExternrefTable0(options));
    if (ret[2]) {
        throw takeFromExternrefTable0(ret[1]);
    }
    return takeFromExternrefTable0(ret[0]);
}

/**
 * The Lissajous-ellipse fit of the two Hall channels d1 (sin) and d2 (cos): offsets,
 * amplitudes and phase error.
 * @param {number[] | Float64Array} d1
 * @param {number[] | Float64Array} d2
 * @returns {HallEllipse}
 */
export function hallEllipse(d1, d2) {
    const ret = wasm.hallEllipse(d1, d2);
    if (ret[2]) {
        throw takeFromExternrefTable0(ret[1]);
    }
    return takeFromExternrefTable0(ret[0]);
}

/**
 * Per-tooth error of a Hall angle against a reference encoder (Figure C.4), motor-phase rad:
 * mean and band per phase bin (`bins`, default 64) and per tooth, and the RMS.
 * @param {number[] | Float64Array} hallPhi
 * @param {number[] | Float64Array} reference
 * @param {number} teeth
 * @param {{bins?: number}} [options]
 * @returns {ToothErrorStats}
 */
export function hallToothStats(hallPhi, reference, teeth, options) {
    const val1 = +teeth;
    const ret = wasm.hallToothStats(hallPhi, reference, val1, isLikeNone(options) ? 0 : addToExternrefTable0(options));
    if (ret[2]) {
        throw takeFromExternrefTable0(ret[1]);
    }
    return takeFromExternrefTable0(ret[0]);
}

/**
 * Validate a kernel spec and name every hyperparameter → `{hyperparameters: [{path, name,
 * value, bounds, fixed}], inputDims}` (`path` like `factors[0].lengthscale[1]`).
 * @param {KernelSpec} kernel
 * @returns {KernelInfo}
 */
export function kernelInfo(kernel) {
    const ret = wasm.kernelInfo(kernel);
    if (ret[2]) {
        throw takeFromExternrefTable0(ret[1]);
    }
    return takeFromExternrefTable0(ret[0]);
}

/**
 * The kernel leaves the core knows, `[{type, params: [{name, default, perDimension}],
 * settings?: [{name, default}]}]`: the one leaf table, which the page's kernel builder and
 * the TypeScript types follow.
 * @returns {KernelLeaf[]}
 */
export function kernelLeaves() {
    const ret = wasm.kernelLeaves();
    if (ret[2]) {
        throw takeFromExternrefTable0(ret[1]);
    }
    return takeFromExternrefTable0(ret[0]);
}

/**
 * The kernel matrix K(xa, xb) as a row-major Float64Array (`xb` omitted: K(xa, xa), with
 * white-noise terms on its diagonal).
 * @param {KernelSpec} kernel
 * @param {Points} xa
 * @param {Points} [xb]
 * @returns {Float64Array}
 */
export function kernelMatrix(kernel, xa, xb) {
    const ret = wasm.kernelMatrix(kernel, xa, isLikeNone(xb) ? 0 : addToExternrefTable0(xb));
    if (ret[2]) {
        throw takeFromExternrefTable0(ret[1]);
    }
    return takeFromExternrefTable0(ret[0]);
}

/**
 * The page's kernel presets from the core, `{dims, teeth?: 4, axis?: 0}` → `[{id, label,
 * kernel, noise, optimize, mean, fourier?}]` for `dims` input columns; `cpa` is the CPA
 * preset's stage-1 kernel for `axis` with `teeth`.
 * @param {KernelPresetOptions} options
 * @returns {KernelPreset[]}
 */
export function kernelPresets(options) {
    const ret = wasm.kernelPresets(options);
    if (ret[2]) {
        throw takeFromExternrefTable0(ret[1]);
    }
    return takeFromExternrefTable0(ret[0]);
}

/**
 * The closed-form prior spectrum (Corollary 1) of a stationary kernel at `freqs` (number[]
 * for 1-D, rows for D dimensions) → `{freq, psd, dims, variance, lines?}`; periodic kernels
 * have a line spectrum (`lines: {freq, power}`). Options: `oneSided`, `dx`.
 * @param {KernelSpec} kernel
 * @param {Points} freqs
 * @param {KernelPsdOptions} [options]
 * @returns {KernelPsdResult}
 */
export function kernelPsd(kernel, freqs, options) {
    const ret = wasm.kernelPsd(kernel, freqs, isLikeNone(options) ? 0 : addToExternrefTable0(options));
    if (ret[2]) {
        throw takeFromExternrefTable0(ret[1]);
    }
    return takeFromExternrefTable0(ret[0]);
}

/**
 * Monte Carlo shard `firstRun .. firstRun + runs` of Case 2.1/2.2, single-threaded:
 * `{case, runs, seed, firstRun?, n1?, methods?, restarts0?, restarts1?, maxIter?,
 * onProgress?}` → `{J: {method: Float64Array}, summary, winRate, distribution, errors, ...}`;
 * `onProgress(done, total)` is called after every run.
 * @param {MonteCarloOptions} options
 * @returns {MonteCarloResult}
 */
export function monteCarloCase2(options) {
    const ret = wasm.monteCarloCase2(options);
    if (ret[2]) {
        throw takeFromExternrefTable0(ret[1]);
    }
    return takeFromExternrefTable0(ret[0]);
}

/**
 * The default optical set-up (laser, static mirror, CPA and PTB mirrors, OPS), in metres; pass
 * it (or a partial override: omitted fields keep the default) to every `geometry` argument.
 * @returns {OpsGeometry}
 */
export function opsDefaultGeometry() {
    const ret = wasm.opsDefaultGeometry();
    if (ret[2]) {
        throw takeFromExternrefTable0(ret[1]);
    }
    return takeFromExternrefTable0(ret[0]);
}

/**
 * Trace the laser at CPA orientation `phi = [φz, φx]` and PTB orientation `theta = [θz, θx]`
 * (radians) → `{x, y, valid, reason?, path}`: the spot on the OPS in metres, or `x = y =
 * null` with `reason` when the ray misses.
 * @param {OpsGeometry} geometry
 * @param {[number, number]} phi
 * @param {[number, number]} theta
 * @returns {OpsForward}
 */
export function opsForward(geometry, phi, theta) {
    const ret = wasm.opsForward(geometry, phi, theta);
    if (ret[2]) {
        throw takeFromExternrefTable0(ret[1]);
    }
    return takeFromExternrefTable0(ret[0]);
}

/**
 * The optical gain G_opt (m/rad) at the aligned orientation `phi`, with det, cond, singular
 * values and F_opt = G_opt⁻¹ (`inverse`, when cond ≤ maxCond; else `reason`). Options:
 * `method` "analytic" (default) or "central" differences with `step`, `maxCond` (default 1e8).
 * @param {OpsGeometry} geometry
 * @param {[number, number]} phi
 * @param {OpticalGainOptions} [options]
 * @returns {OpticalGain}
 */
export function opticalGain(geometry, phi, options) {
    const ret = wasm.opticalGain(geometry, phi, isLikeNone(options) ? 0 : addToExternrefTable0(options));
    if (ret[2]) {
        throw takeFromExternrefTable0(ret[1]);
    }
    return takeFromExternrefTable0(ret[0]);
}

/**
 * Parse CSV text → `{columns, rows, data: {name: Float64Array}, warnings, metadata, units,
 * timeColumn, delimiter, decimal, headerLine}` (the `CsvTable` type; the formats read are in
 * pkg/README.md, "parseCsv"). Options: `delimiter` (detected by default: ",", ";" or "\t"),
 * `units` (one unit for every column without one, or `{column: unit}`: rad, mrad, urad,
 * deg, arcmin, arcsec; converted to radians; a column's unit in the header must agree),
 * `name` (names the file in errors). A bad cell throws `kind: "csv"` with `line` and
 * `column`.
 * @param {string} text
 * @param {CsvOptions} [options]
 * @returns {CsvTable}
 */
export function parseCsv(text, options) {
    const ret = wasm.parseCsv(text, isLikeNone(options) ? 0 : addToExternrefTable0(options));
    if (ret[2]) {
        throw takeFromExternrefTable0(ret[1]);
    }
    return takeFromExternrefTable0(ret[0]);
}

/**
 * The periodogram of an evenly sampled signal, as scipy.signal.periodogram → `{freq, psd}`
 * (window "boxcar" by default; `dx` or `fs` required).
 * @param {number[] | Float64Array} signal
 * @param {EstimatorOptions} options
 * @returns {Psd}
 */
export function periodogram(signal, options) {
    const ret = wasm.periodogram(signal, options);
    if (ret[2]) {
        throw takeFromExternrefTable0(ret[1]);
    }
    return takeFromExternrefTable0(ret[0]);
}

/**
 * Where to measure next (thesis ch. 6): choose up to `maxPoints` of the `candidates` that
 * minimise a posterior-uncertainty `metric` (rmsStd, maxStd, totalPower, bandPower), with
 * the hyperparameters fixed. `source` (or `request.model` / `request.cascade`) is a fitted
 * `GpModel` or a `Cascade` (stage `request.stage`, default 0); without one the request
 * carries its own prior `{kernel, noise?, mean?, existing?}`. → `{points: {data, dims},
 * indices, metric: Float64Array (metric[0] before any point), metricType, target, reached,
 * n, hyperparametersFixed, note, strategy, engine, features, noiseVariance}`. Errors name the
 * field (`candidates`, `metric.band`, `maxPoints`, …).
 * @param {PlanRequest} request
 * @param {GpModel | Cascade} [source]
 * @returns {PlanResult}
 */
export function planCalibration(request, source) {
    const ret = wasm.planCalibration(request, isLikeNone(source) ? 0 : addToExternrefTable0(source));
    if (ret[2]) {
        throw takeFromExternrefTable0(ret[1]);
    }
    return takeFromExternrefTable0(ret[0]);
}

/**
 * Principal case "A" | "B" | "C" | "D" of thesis §4.3.2 with `n` samples: the OPS spot path
 * `{x, y}` while φ sweeps `{phiZ, phiX}`, the fixed `deltaTheta` and the path's `winding`.
 * @param {OpsGeometry} geometry
 * @param {"A" | "B" | "C" | "D"} caseName
 * @param {number} n
 * @returns {PrincipalCase}
 */
export function principalCase(geometry, caseName, n) {
    const ret = wasm.principalCase(geometry, caseName, n);
    if (ret[2]) {
        throw takeFromExternrefTable0(ret[1]);
    }
    return takeFromExternrefTable0(ret[0]);
}

/**
 * Simulated alignment data (thesis Figure 4.10): aligned orientations (`phi`, `grid` or
 * `random`), PTB perturbations and the recorded OPS readings → `AlignmentData`, the columns
 * `{phiZ, phiX, xOps, yOps, dthetaZ, dthetaX}` that `fitOpsInverse` takes.
 * @param {OpsGeometry} geometry
 * @param {AlignmentSpec} spec
 * @returns {AlignmentData}
 */
export function simulateAlignmentData(geometry, spec) {
    const ret = wasm.simulateAlignmentData(geometry, spec);
    if (ret[2]) {
        throw takeFromExternrefTable0(ret[1]);
    }
    return takeFromExternrefTable0(ret[0]);
}

/**
 * One simulated run of Case 2.1/2.2 (eq. 2.38): `{case, seed, n1?: 100, run?: 0}` →
 * `{case, d2: {y2, y3}, d1: {y1, y2}, truth: {y1, y3}, rejections}`: the two data sets as
 * 1-D Float64Array columns (D2: bench y2 vs reference y3; D1: device y1 vs bench y2) and the
 * truth on the 2000-point J grid (f_{1→3}).
 * @param {Case2Options} options
 * @returns {Case2Simulation}
 */
export function simulateCase2(options) {
    const ret = wasm.simulateCase2(options);
    if (ret[2]) {
        throw takeFromExternrefTable0(ret[1]);
    }
    return takeFromExternrefTable0(ret[0]);
}

/**
 * Simulate the §4.5.4 case: `{seed, teeth?: 4, n2?: 25, n1?: 6400}` → `{stage0, stage1,
 * heldOut}`: stage 0 (PTB vs theodolite, n2 points), stage 1 (CPA vs PTB, n1 points) and the
 * held-out cell centres, each `{truth, ptb, cpa, theodolite}` of row-major 2-column Points
 * `{data, dims: 2}` (columns φ_z, φ_x) in radians.
 * @param {CpaSimulationOptions} options
 * @returns {CpaSimulation}
 */
export function simulateCpa(options) {
    const ret = wasm.simulateCpa(options);
    if (ret[2]) {
        throw takeFromExternrefTable0(ret[1]);
    }
    return takeFromExternrefTable0(ret[0]);
}

/**
 * Closed-loop alignment like `OpsInverse.simulateClosedLoop`, driven by the true F_opt of the
 * forward model (damped by 1e−3·σ_max near the singular elevations): the reference run.
 * @param {OpsGeometry} geometry
 * @param {ClosedLoopSpec} spec
 * @returns {ClosedLoopRun}
 */
export function simulateOpsClosedLoop(geometry, spec) {
    const ret = wasm.simulateOpsClosedLoop(geometry, spec);
    if (ret[2]) {
        throw takeFromExternrefTable0(ret[1]);
    }
    return takeFromExternrefTable0(ret[0]);
}

/**
 * Spatial → temporal PSD (§3.4): `temporalPsd({freq, psd}, {speed})` at constant speed
 * (S_t(f) = S_x(f/v)/|v|) → `{freq, psd}`, or `temporalPsd(model, {trajectory,
 * ...uncertaintyPsd options})` along a motion x(t) (Procedure 3) → an uncertainty PSD in Hz
 * with `dt`.
 * @param {Psd | GpModel} source
 * @param {{speed: number} | (UncertaintyPsdOptions & {trajectory: Trajectory})} options
 * @returns {Psd | UncertaintyPsdResult}
 */
export function temporalPsd(source, options) {
    const ret = wasm.temporalPsd(source, options);
    if (ret[2]) {
        throw takeFromExternrefTable0(ret[1]);
    }
    return takeFromExternrefTable0(ret[0]);
}

/**
 * The uncertainty PSD of a `GpModel` or a `Cascade` on `grid` (the same as
 * `source.uncertaintyPsd(grid, options)`; a 2-D path, e.g. an azimuth sweep at fixed
 * elevation, takes its spacing from `options.dx`), or of an explicit covariance `{cov}` (M × M, row-major or rows; give
 * `options.dx`, or a `grid` to take the spacing from) → `{freq, psd, totalPower, ...}`.
 * @param {GpModel | Cascade | {cov: Float64Array | number[] | number[][]}} source
 * @param {Points} [grid]
 * @param {UncertaintyPsdOptions} [options]
 * @returns {UncertaintyPsdResult}
 */
export function uncertaintyPsd(source, grid, options) {
    const ret = wasm.uncertaintyPsd(source, isLikeNone(grid) ? 0 : addToExternrefTable0(grid), isLikeNone(options) ? 0 : addToExternrefTable0(options));
    if (ret[2]) {
        throw takeFromExternrefTable0(ret[1]);
    }
    return takeFromExternrefTable0(ret[0]);
}

/**
 * The version of cascal this package was built from (Cargo.toml's, e.g. "0.1.0").
 * @returns {string}
 */
export function version() {
    let deferred1_0;
    let deferred1_1;
    try {
        const ret = wasm.version();
        deferred1_0 = ret[0];
        deferred1_1 = ret[1];
        return getStringFromWasm0(ret[0], ret[1]);
    } finally {
        wasm.__wbindgen_free(deferred1_0, deferred1_1, 1);
    }
}

/**
 * Welch's PSD estimate of an evenly sampled signal, as scipy.signal.welch → `{freq, psd}`
 * (window "hann" by default; `dx` or `fs` required; nperseg, noverlap, nfft, detrend,
 * scaling, average, oneSided as in scipy).
 * @param {number[] | Float64Array} signal
 * @param {EstimatorOptions} options
 * @returns {Psd}
 */
export function welch(signal, options) {
    const ret = wasm.welch(signal, options);
    if (ret[2]) {
        throw takeFromExternrefTable0(ret[1]);
    }
    return takeFromExternrefTable0(ret[0]);
}
function __wbg_get_imports() {
    const import0 = {
        __proto__: null,
        __wbg_Error_208446807d0d1e30: function(arg0, arg1) {
            const ret = Error(getStringFromWasm0(arg0, arg1));
            return ret;
        },
        __wbg_String_8564e559799eccda: function(arg0, arg1) {
            const ret = String(arg1);
            const ptr1 = passStringToWasm0(ret, wasm.__wbindgen_malloc, wasm.__wbindgen_realloc);
            const len1 = WASM_VECTOR_LEN;
            getDataViewMemory0().setInt32((arg0 >>> 0) + 4 * 1, len1, true);
            getDataViewMemory0().setInt32((arg0 >>> 0) + 4 * 0, ptr1, true);
        },
        __wbg___wbindgen_boolean_get_4f1baf9a00be3c74: function(arg0) {
            const v = arg0;
            const ret = typeof(v) === 'boolean' ? v : undefined;
            return isLikeNone(ret) ? 0xFFFFFF : ret ? 1 : 0;
        },
        __wbg___wbindgen_is_bigint_5fa10641e039d3ef: function(arg0) {
            const ret = typeof(arg0) === 'bigint';
            return ret;
        },
        __wbg___wbindgen_is_function_741ff2bb612836f5: function(arg0) {
            const ret = typeof(arg0) === 'function';
            return ret;
        },
        __wbg___wbindgen_is_null_c22311b1cc228e3a: function(arg0) {
            const ret = arg0 === null;
            return ret;
        },
        __wbg___wbindgen_is_object_8b968c3ab8e96595: function(arg0) {
            const val = arg0;
            const ret = typeof(val) === 'object' && val !== null;
            return ret;
        },
        __wbg___wbindgen_is_string_fc456fee5d3317de: function(arg0) {
            const ret = typeof(arg0) === 'string';
            return ret;
        },
        __wbg___wbindgen_is_symbol_f846131a047725ea: function(arg0) {
            const ret = typeof(arg0) === 'symbol';
            return ret;
        },
        __wbg___wbindgen_is_undefined_be5b34249ff1fc15: function(arg0) {
            const ret = arg0 === undefined;
            return ret;
        },
        __wbg___wbindgen_number_get_934b640d0889af78: function(arg0, arg1) {
            const obj = arg1;
            const ret = typeof(obj) === 'number' ? obj : undefined;
            getDataViewMemory0().setFloat64((arg0 >>> 0) + 8 * 1, isLikeNone(ret) ? 0 : ret, true);
            getDataViewMemory0().setInt32((arg0 >>> 0) + 4 * 0, !isLikeNone(ret), true);
        },
        __wbg___wbindgen_string_get_7ce8eee7fd327545: function(arg0, arg1) {
            const obj = arg1;
            const ret = typeof(obj) === 'string' ? obj : undefined;
            var ptr1 = isLikeNone(ret) ? 0 : passStringToWasm0(ret, wasm.__wbindgen_malloc, wasm.__wbindgen_realloc);
            var len1 = WASM_VECTOR_LEN;
            getDataViewMemory0().setInt32((arg0 >>> 0) + 4 * 1, len1, true);
            getDataViewMemory0().setInt32((arg0 >>> 0) + 4 * 0, ptr1, true);
        },
        __wbg___wbindgen_throw_4c88d8bf264fd984: function(arg0, arg1) {
            throw new Error(getStringFromWasm0(arg0, arg1));
        },
        __wbg_assign_6b6bb30388088072: function(arg0, arg1) {
            const ret = Object.assign(arg0, arg1);
            return ret;
        },
        __wbg_call_a410eb4b59ed5965: function() { return handleError(function (arg0, arg1, arg2) {
            const ret = arg0.call(arg1, arg2);
            return ret;
        }, arguments); },
        __wbg_call_fc92fee6137d452d: function() { return handleError(function (arg0, arg1, arg2, arg3) {
            const ret = arg0.call(arg1, arg2, arg3);
            return ret;
        }, arguments); },
        __wbg_cascade_new: function(arg0) {
            const ret = Cascade.__wrap(arg0);
            return ret;
        },
        __wbg_deleteProperty_3ad7a085da623822: function() { return handleError(function (arg0, arg1) {
            const ret = Reflect.deleteProperty(arg0, arg1);
            return ret;
        }, arguments); },
        __wbg_entries_7bb1459bd9b5c2b9: function(arg0) {
            const ret = Object.entries(arg0);
            return ret;
        },
        __wbg_from_eac91875c8a5ffa4: function(arg0) {
            const ret = Array.from(arg0);
            return ret;
        },
        __wbg_get_2080c49015e35254: function() { return handleError(function (arg0, arg1) {
            const ret = Reflect.get(arg0, arg1);
            return ret;
        }, arguments); },
        __wbg_get_d7176cfb76d71114: function(arg0, arg1) {
            const ret = arg0[arg1 >>> 0];
            return ret;
        },
        __wbg_get_unchecked_e6325ad374eff861: function(arg0, arg1) {
            const ret = arg0[arg1 >>> 0];
            return ret;
        },
        __wbg_gpmodel_new: function(arg0) {
            const ret = GpModel.__wrap(arg0);
            return ret;
        },
        __wbg_has_2c4d5cf25ec8c1cf: function() { return handleError(function (arg0, arg1) {
            const ret = Reflect.has(arg0, arg1);
            return ret;
        }, arguments); },
        __wbg_instanceof_DataView_c848a927e99fc10e: function(arg0) {
            let result;
            try {
                result = arg0 instanceof DataView;
            } catch (_) {
                result = false;
            }
            const ret = result;
            return ret;
        },
        __wbg_instanceof_Float64Array_4acace5b49aaf791: function(arg0) {
            let result;
            try {
                result = arg0 instanceof Float64Array;
            } catch (_) {
                result = false;
            }
            const ret = result;
            return ret;
        },
        __wbg_isArray_bcf1376d0d732d08: function(arg0) {
            const ret = Array.isArray(arg0);
            return ret;
        },
        __wbg_isView_7c4f5a7c257b3a84: function(arg0) {
            const ret = ArrayBuffer.isView(arg0);
            return ret;
        },
        __wbg_length_5a8bb8abe1e54e15: function(arg0) {
            const ret = arg0.length;
            return ret;
        },
        __wbg_length_b03a0fabb109b1e9: function(arg0) {
            const ret = arg0.length;
            return ret;
        },
        __wbg_new_22589e9be6cca455: function(arg0) {
            const ret = new Float64Array(arg0);
            return ret;
        },
        __wbg_new_37eb45aaf5eeb820: function() {
            const ret = new Array();
            return ret;
        },
        __wbg_new_7075786089b89c5e: function() {
            const ret = new Map();
            return ret;
        },
        __wbg_new_787b9fb330d55d78: function(arg0, arg1) {
            const ret = new Error(getStringFromWasm0(arg0, arg1));
            return ret;
        },
        __wbg_new_cd4348290afae586: function() {
            const ret = new Object();
            return ret;
        },
        __wbg_new_from_slice_aaf85a9746711968: function(arg0, arg1) {
            const ret = new Float64Array(getArrayF64FromWasm0(arg0, arg1));
            return ret;
        },
        __wbg_new_from_slice_d9c5662e7fd80ccd: function(arg0, arg1) {
            const ret = new Int8Array(getArrayI8FromWasm0(arg0, arg1));
            return ret;
        },
        __wbg_now_043d245551b22f9c: function(arg0) {
            const ret = arg0.now();
            return ret;
        },
        __wbg_now_463ac581d2fc7ea3: function() {
            const ret = Date.now();
            return ret;
        },
        __wbg_now_e7c6795a7f81e10f: function(arg0) {
            const ret = arg0.now();
            return ret;
        },
        __wbg_performance_7e4e4494fdc9d07a: function(arg0) {
            const ret = arg0.performance;
            return ret;
        },
        __wbg_prototypesetcall_a366c038a3918afa: function(arg0, arg1, arg2) {
            Float64Array.prototype.set.call(getArrayF64FromWasm0(arg0, arg1), arg2);
        },
        __wbg_push_c9f4893fc209f768: function(arg0, arg1) {
            const ret = arg0.push(arg1);
            return ret;
        },
        __wbg_set_2793479888329cb6: function() { return handleError(function (arg0, arg1, arg2) {
            const ret = Reflect.set(arg0, arg1, arg2);
            return ret;
        }, arguments); },
        __wbg_set_8282f7e0d2d01336: function(arg0, arg1, arg2) {
            const ret = arg0.set(arg1, arg2);
            return ret;
        },
        __wbg_set_d2d33b52458e984a: function(arg0, arg1, arg2) {
            arg0[arg1 >>> 0] = arg2;
        },
        __wbg_set_e4b9a833d288759a: function(arg0, arg1, arg2) {
            arg0[arg1] = arg2;
        },
        __wbg_static_accessor_GLOBAL_THIS_003ee833af9699fc: function() {
            const ret = typeof globalThis === 'undefined' ? undefined : globalThis;
            return isLikeNone(ret) ? 0 : addToExternrefTable0(ret);
        },
        __wbg_static_accessor_GLOBAL_e4293fb22cbe77da: function() {
            const ret = typeof global === 'undefined' ? undefined : global;
            return isLikeNone(ret) ? 0 : addToExternrefTable0(ret);
        },
        __wbg_static_accessor_SELF_53bb20457401453d: function() {
            const ret = typeof self === 'undefined' ? undefined : self;
            return isLikeNone(ret) ? 0 : addToExternrefTable0(ret);
        },
        __wbg_static_accessor_WINDOW_b5e0810bfecb7feb: function() {
            const ret = typeof window === 'undefined' ? undefined : window;
            return isLikeNone(ret) ? 0 : addToExternrefTable0(ret);
        },
        __wbg_warn_228ff2257384d295: function(arg0) {
            console.warn(arg0);
        },
        __wbindgen_generic_0000000000000001: function(arg0) {
            // Cast intrinsic for `F64 -> Externref`.
            const ret = arg0;
            return ret;
        },
        __wbindgen_generic_0000000000000002: function(arg0) {
            // Cast intrinsic for `I64 -> Externref`.
            const ret = arg0;
            return ret;
        },
        __wbindgen_generic_0000000000000003: function(arg0, arg1) {
            // Cast intrinsic for `Ref(String) -> Externref`.
            const ret = getStringFromWasm0(arg0, arg1);
            return ret;
        },
        __wbindgen_generic_0000000000000004: function(arg0) {
            // Cast intrinsic for `U64 -> Externref`.
            const ret = BigInt.asUintN(64, arg0);
            return ret;
        },
        __wbindgen_init_externref_table: function() {
            const table = wasm.__wbindgen_externrefs;
            table.set(0, undefined);
            table.set(1024, undefined);
            table.set(1025, null);
            table.set(1026, true);
            table.set(1027, false);
        },
    };
    return {
        __proto__: null,
        "./cascal_bg.js": import0,
    };
}

const CascadeFinalization = (typeof FinalizationRegistry === 'undefined')
    ? { register: () => {}, unregister: () => {} }
    : new FinalizationRegistry(ptr => wasm.__wbg_cascade_free(ptr, 1));
const CpaLookupFinalization = (typeof FinalizationRegistry === 'undefined')
    ? { register: () => {}, unregister: () => {} }
    : new FinalizationRegistry(ptr => wasm.__wbg_cpalookup_free(ptr, 1));
const GpModelFinalization = (typeof FinalizationRegistry === 'undefined')
    ? { register: () => {}, unregister: () => {} }
    : new FinalizationRegistry(ptr => wasm.__wbg_gpmodel_free(ptr, 1));
const LookupCascadeFinalization = (typeof FinalizationRegistry === 'undefined')
    ? { register: () => {}, unregister: () => {} }
    : new FinalizationRegistry(ptr => wasm.__wbg_lookupcascade_free(ptr, 1));
const OpsInverseFinalization = (typeof FinalizationRegistry === 'undefined')
    ? { register: () => {}, unregister: () => {} }
    : new FinalizationRegistry(ptr => wasm.__wbg_opsinverse_free(ptr, 1));
const SweepCalibrationFinalization = (typeof FinalizationRegistry === 'undefined')
    ? { register: () => {}, unregister: () => {} }
    : new FinalizationRegistry(ptr => wasm.__wbg_sweepcalibration_free(ptr, 1));

function addToExternrefTable0(obj) {
    const idx = wasm.__externref_table_alloc();
    wasm.__wbindgen_externrefs.set(idx, obj);
    return idx;
}

function getArrayF64FromWasm0(ptr, len) {
    ptr = ptr >>> 0;
    return getFloat64ArrayMemory0().subarray(ptr / 8, ptr / 8 + len);
}

function getArrayI8FromWasm0(ptr, len) {
    ptr = ptr >>> 0;
    return getInt8ArrayMemory0().subarray(ptr / 1, ptr / 1 + len);
}

let cachedDataViewMemory0 = null;
function getDataViewMemory0() {
    if (cachedDataViewMemory0 === null || cachedDataViewMemory0.buffer.detached === true || (cachedDataViewMemory0.buffer.detached === undefined && cachedDataViewMemory0.buffer !== wasm.memory.buffer)) {
        cachedDataViewMemory0 = new DataView(wasm.memory.buffer);
    }
    return cachedDataViewMemory0;
}

let cachedFloat64ArrayMemory0 = null;
function getFloat64ArrayMemory0() {
    if (cachedFloat64ArrayMemory0 === null || cachedFloat64ArrayMemory0.byteLength === 0) {
        cachedFloat64ArrayMemory0 = new Float64Array(wasm.memory.buffer);
    }
    return cachedFloat64ArrayMemory0;
}

let cachedInt8ArrayMemory0 = null;
function getInt8ArrayMemory0() {
    if (cachedInt8ArrayMemory0 === null || cachedInt8ArrayMemory0.byteLength === 0) {
        cachedInt8ArrayMemory0 = new Int8Array(wasm.memory.buffer);
    }
    return cachedInt8ArrayMemory0;
}

function getStringFromWasm0(ptr, len) {
    ptr = ptr >>> 0;
    return decodeText(getUint8ArrayMemory0().subarray(ptr, ptr + len));
}

let cachedUint8ArrayMemory0 = null;
function getUint8ArrayMemory0() {
    if (cachedUint8ArrayMemory0 === null || cachedUint8ArrayMemory0.byteLength === 0) {
        cachedUint8ArrayMemory0 = new Uint8Array(wasm.memory.buffer);
    }
    return cachedUint8ArrayMemory0;
}

function handleError(f, args) {
    try {
        return f.apply(this, args);
    } catch (e) {
        const idx = addToExternrefTable0(e);
        wasm.__wbindgen_exn_store(idx);
    }
}

function isLikeNone(x) {
    return x === undefined || x === null;
}

function passStringToWasm0(arg, malloc, realloc) {
    if (realloc === undefined) {
        const buf = cachedTextEncoder.encode(arg);
        const ptr = malloc(buf.length, 1) >>> 0;
        getUint8ArrayMemory0().subarray(ptr, ptr + buf.length).set(buf);
        WASM_VECTOR_LEN = buf.length;
        return ptr;
    }

    let len = arg.length;
    let ptr = malloc(len, 1) >>> 0;

    const mem = getUint8ArrayMemory0();

    let offset = 0;

    for (; offset < len; offset++) {
        const code = arg.charCodeAt(offset);
        if (code > 0x7F) break;
        mem[ptr + offset] = code;
    }
    if (offset !== len) {
        if (offset !== 0) {
            arg = arg.slice(offset);
        }
        ptr = realloc(ptr, len, len = offset + arg.length * 3, 1) >>> 0;
        const view = getUint8ArrayMemory0().subarray(ptr + offset, ptr + len);
        const ret = cachedTextEncoder.encodeInto(arg, view);

        offset += ret.written;
        ptr = realloc(ptr, len, offset, 1) >>> 0;
    }

    WASM_VECTOR_LEN = offset;
    return ptr;
}

function takeFromExternrefTable0(idx) {
    const value = wasm.__wbindgen_externrefs.get(idx);
    wasm.__externref_table_dealloc(idx);
    return value;
}

let cachedTextDecoder = new TextDecoder('utf-8', { ignoreBOM: true });
cachedTextDecoder.decode();
const MAX_SAFARI_DECODE_BYTES = 2146435072;
let numBytesDecoded = 0;
function decodeText(bytes) {
    numBytesDecoded += bytes.length;
    if (numBytesDecoded >= MAX_SAFARI_DECODE_BYTES) {
        cachedTextDecoder = new TextDecoder('utf-8', { ignoreBOM: true });
        cachedTextDecoder.decode();
        numBytesDecoded = bytes.length;
    }
    return cachedTextDecoder.decode(bytes);
}

const cachedTextEncoder = new TextEncoder();

if (!('encodeInto' in cachedTextEncoder)) {
    cachedTextEncoder.encodeInto = function (arg, view) {
        const buf = cachedTextEncoder.encode(arg);
        view.set(buf);
        return {
            read: arg.length,
            written: buf.length
        };
    };
}

let WASM_VECTOR_LEN = 0;

let wasmModule, wasmInstance, wasm;
function __wbg_finalize_init(instance, module) {
    wasmInstance = instance;
    wasm = instance.exports;
    wasmModule = module;
    cachedDataViewMemory0 = null;
    cachedFloat64ArrayMemory0 = null;
    cachedInt8ArrayMemory0 = null;
    cachedUint8ArrayMemory0 = null;
    wasm.__wbindgen_start();
    return wasm;
}

async function __wbg_load(module, imports) {
    if (typeof Response === 'function' && module instanceof Response) {
        if (!module.ok) {
            throw new Error(`failed to fetch Wasm: ${module.status} ${module.statusText} fetching '${module.url}'`);
        }

        if (typeof WebAssembly.instantiateStreaming === 'function') {
            try {
                return await WebAssembly.instantiateStreaming(module, imports);
            } catch (e) {
                const validResponse = expectedResponseType(module.type);

                if (validResponse && module.headers.get('Content-Type') !== 'application/wasm') {
                    console.warn("`WebAssembly.instantiateStreaming` failed because your server does not serve Wasm with `application/wasm` MIME type. Falling back to `WebAssembly.instantiate` which is slower. Original error:\n", e);

                } else { throw e; }
            }
        }

        const bytes = await module.arrayBuffer();
        return await WebAssembly.instantiate(bytes, imports);
    } else {
        const instance = await WebAssembly.instantiate(module, imports);

        if (instance instanceof WebAssembly.Instance) {
            return { instance, module };
        } else {
            return instance;
        }
    }

    function expectedResponseType(type) {
        switch (type) {
            case 'basic': case 'cors': case 'default': return true;
        }
        return false;
    }
}

function initSync(module) {
    if (wasm !== undefined) return wasm;


    if (module !== undefined) {
        if (Object.getPrototypeOf(module) === Object.prototype) {
            ({module} = module)
        } else {
            console.warn('using deprecated parameters for `initSync()`; pass a single object instead')
        }
    }

    const imports = __wbg_get_imports();
    if (!(module instanceof WebAssembly.Module)) {
        module = new WebAssembly.Module(module);
    }
    const instance = new WebAssembly.Instance(module, imports);
    return __wbg_finalize_init(instance, module);
}

let __wbg_init_promise;
async function __wbg_init(module_or_path) {
    if (wasm !== undefined) return wasm;
    if (__wbg_init_promise === undefined) {
        __wbg_init_promise = __wbg_init_once(module_or_path);
        __wbg_init_promise.catch(() => { __wbg_init_promise = undefined; });
    }
    return __wbg_init_promise;
}

async function __wbg_init_once(module_or_path) {

    if (module_or_path !== undefined) {
        if (Object.getPrototypeOf(module_or_path) === Object.prototype) {
            ({module_or_path} = module_or_path)
        } else {
            console.warn('using deprecated parameters for the initialization function; pass a single object instead')
        }
    }

    if (module_or_path === undefined) {
        module_or_path = new URL('cascal_bg.wasm', import.meta.url);
    }
    const imports = __wbg_get_imports();

    if (typeof module_or_path === 'string' || (typeof Request === 'function' && module_or_path instanceof Request) || (typeof URL === 'function' && module_or_path instanceof URL)) {
        module_or_path = fetch(module_or_path);
    }

    const { instance, module } = await __wbg_load(await module_or_path, imports);

    return __wbg_finalize_init(instance, module);
}

export { initSync, __wbg_init as default };
