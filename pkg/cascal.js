/* @ts-self-types="./cascal.d.ts" */

/**
 * A fitted cascade f̂_{1→n}.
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
     * Load a cascade file (JSON text or the object `toJSON` returned).
     * @param {any} file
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
     * @returns {number}
     */
    get nStages() {
        const ret = wasm.cascade_nStages(this.__wbg_ptr);
        return ret >>> 0;
    }
    /**
     * The calibrated value at `xq` and its honest band: `{mean, variance, latent, noise,
     * upstream}` with `variance = latent + noise + upstream`; `{cov: true}` adds the final
     * stage's latent covariance (row-major).
     * @param {Points} xq
     * @param {{cov?: boolean} | undefined} options
     * @returns {BandPrediction}
     */
    predict(xq, options) {
        const ret = wasm.cascade_predict(this.__wbg_ptr, xq, options);
        if (ret[2]) {
            throw takeFromExternrefTable0(ret[1]);
        }
        return takeFromExternrefTable0(ret[0]);
    }
    /**
     * @returns {string}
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
     * The cascade file as a plain object (`JSON.stringify(cascade)` writes it).
     * @returns {any}
     */
    toJSON() {
        const ret = wasm.cascade_toJSON(this.__wbg_ptr);
        if (ret[2]) {
            throw takeFromExternrefTable0(ret[1]);
        }
        return takeFromExternrefTable0(ret[0]);
    }
}
if (Symbol.dispose) Cascade.prototype[Symbol.dispose] = Cascade.prototype.free;

/**
 * The 2-D periodic bilinear lookup-table cascade (Alternative 2) for one axis; rows in grid
 * order (φ_z outer) as simulateCpa returns them.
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
     * @param {any} file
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
     * Calibrated angle at CPA readings `xq`.
     * @param {Points} xq
     * @returns {Float64Array}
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
     * @returns {any}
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
 * A fitted Gaussian-process model.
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
     * k-fold cross-validation at the fitted hyperparameters: `{folds, seed, rms, foldRms}`.
     * @param {number} folds
     * @param {number | undefined} seed
     * @returns {CrossValidation}
     */
    crossValidate(folds, seed) {
        const ret = wasm.gpmodel_crossValidate(this.__wbg_ptr, folds, seed);
        if (ret[2]) {
            throw takeFromExternrefTable0(ret[1]);
        }
        return takeFromExternrefTable0(ret[0]);
    }
    /**
     * The engine that fitted the model: "dense" or "fourier".
     * @returns {string}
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
     * Fit `{x, y, kernel, mean?, noise?, optimize?, jitter?, engine?, fourier?}` on the
     * engine `engine` ("auto" by default: exact for the kernel, cheapest for N).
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
     * Load a model file (JSON text or the object `toJSON` returned).
     * @param {any} model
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
     * @returns {number}
     */
    logMarginalLikelihood() {
        const ret = wasm.gpmodel_logMarginalLikelihood(this.__wbg_ptr);
        return ret;
    }
    /**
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
     * Predictive mean and variance at `xq`; `{cov: true}` adds the row-major covariance.
     * @param {Points} xq
     * @param {{cov?: boolean} | undefined} options
     * @returns {Prediction}
     */
    predict(xq, options) {
        const ret = wasm.gpmodel_predict(this.__wbg_ptr, xq, options);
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
     * `n` posterior samples at `xq` (row-major n × M) from a generator seeded with `seed`.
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
     * The model file as a plain object (so `JSON.stringify(model)` writes it).
     * @returns {any}
     */
    toJSON() {
        const ret = wasm.gpmodel_toJSON(this.__wbg_ptr);
        if (ret[2]) {
            throw takeFromExternrefTable0(ret[1]);
        }
        return takeFromExternrefTable0(ret[0]);
    }
    /**
     * The PSD of this model's modelling uncertainty on `grid` (Algorithm 2, or its exact
     * expectation): Σ = predictive covariance (+ σn²I unless includeNoise is false).
     * @param {Points} grid
     * @param {UncertaintyPsdOptions | undefined} options
     * @returns {UncertaintyPsdResult}
     */
    uncertaintyPsd(grid, options) {
        const ret = wasm.gpmodel_uncertaintyPsd(this.__wbg_ptr, grid, options);
        if (ret[2]) {
            throw takeFromExternrefTable0(ret[1]);
        }
        return takeFromExternrefTable0(ret[0]);
    }
}
if (Symbol.dispose) GpModel.prototype[Symbol.dispose] = GpModel.prototype.free;

/**
 * A cascade of lookup tables (Alternative 2, 1-D).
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
     * @param {any} file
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
     * The calibrated value at first-stage readings `xq` (1-D).
     * @param {number[] | Float64Array} xq
     * @returns {{mean: Float64Array}}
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
     * @returns {any}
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
 * A fitted inverse optical kinematic model F̂(φ) (GP or OLS).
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
     * Relative RMS error on held-out data, split at |cos φx| = `threshold` (default 0.3).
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
     * Hyperparameters (GP) or coefficients (OLS).
     * @returns {any}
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
     * @param {any} file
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
     * F̂(φ) = [[f11, f12], [f21, f22]] in rad/m.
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
     * Δθ̂ for every row of `data` (only phiZ, phiX, xOps, yOps are used; dtheta* may be zeros).
     * @param {AlignmentData} data
     * @returns {{dthetaZ: Float64Array, dthetaX: Float64Array}}
     */
    predict(data) {
        const ret = wasm.opsinverse_predict(this.__wbg_ptr, data);
        if (ret[2]) {
            throw takeFromExternrefTable0(ret[1]);
        }
        return takeFromExternrefTable0(ret[0]);
    }
    /**
     * Closed-loop alignment (PTB master, CPA slave) driven by this F̂.
     * @param {OpsGeometry} geometry_js
     * @param {ClosedLoopSpec} spec
     * @returns {ClosedLoopRun}
     */
    simulateClosedLoop(geometry_js, spec) {
        const ret = wasm.opsinverse_simulateClosedLoop(this.__wbg_ptr, geometry_js, spec);
        if (ret[2]) {
            throw takeFromExternrefTable0(ret[1]);
        }
        return takeFromExternrefTable0(ret[0]);
    }
    /**
     * The model file (`cascal.ops-inverse`) as a plain object; `JSON.stringify(inverse)`
     * writes it.
     * @returns {any}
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
 * Deprecated: use `GpModel.fit({..., engine: "fourier"})`.
 */
export class StructuredGp {
    __destroy_into_raw() {
        const ptr = this.__wbg_ptr;
        this.__wbg_ptr = 0;
        StructuredGpFinalization.unregister(this);
        return ptr;
    }
    free() {
        const ptr = this.__destroy_into_raw();
        wasm.__wbg_structuredgp_free(ptr, 0);
    }
    /**
     * Deprecated: `GpModel.fit({...request, engine: "fourier"})`.
     * @param {FitRequest} request
     * @returns {GpModel}
     */
    static fit(request) {
        const ret = wasm.structuredgp_fit(request);
        if (ret[2]) {
            throw takeFromExternrefTable0(ret[1]);
        }
        return GpModel.__wrap(ret[0]);
    }
    /**
     * Deprecated: `GpModel.fromJSON(file)`.
     * @param {any} model
     * @returns {GpModel}
     */
    static fromJSON(model) {
        const ret = wasm.structuredgp_fromJSON(model);
        if (ret[2]) {
            throw takeFromExternrefTable0(ret[1]);
        }
        return GpModel.__wrap(ret[0]);
    }
}
if (Symbol.dispose) StructuredGp.prototype[Symbol.dispose] = StructuredGp.prototype.free;

/**
 * The recommended stage specs `{stages: [stage0, stage1], propagation}` for axis 0 (z) or 1 (x).
 * @param {{teeth?: number; axis: number; form?: "sum" | "product"; referenceNoiseVariance?: number}} options
 * @returns {any}
 */
export function cpaPreset(options) {
    const ret = wasm.cpaPreset(options);
    if (ret[2]) {
        throw takeFromExternrefTable0(ret[1]);
    }
    return takeFromExternrefTable0(ret[0]);
}

/**
 * Cumulative power (low → high frequency), total power, RMS and 1σ/2σ/3σ levels.
 * @param {number[] | Float64Array} freq
 * @param {number[] | Float64Array} psd
 * @param {{rule?: "bins" | "trapezoid"} | undefined} options
 * @returns {CumulativePowerResult}
 */
export function cumulativePower(freq, psd, options) {
    const ret = wasm.cumulativePower(freq, psd, options);
    if (ret[2]) {
        throw takeFromExternrefTable0(ret[1]);
    }
    return takeFromExternrefTable0(ret[0]);
}

/**
 * Dynamic error budget (Procedure 2, eq. 3.1–3.3).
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
 * Which engine each stage of `request` would run on, the memory it needs and the cost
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
 * Fit `{stages, propagation?, optimize?, warmStart?, jitter?, engine?, fourier?, cvFolds?,
 * onProgress?}`; `onProgress(event)` is called after every likelihood evaluation.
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
 * Fit `{stage0: {input, target}, stage1: {input, reference}, axis, teeth?, form?,
 * propagation?, optimize?, cvFolds?, referenceNoiseVariance?, onProgress?}`: the CPA preset
 * with these readings through `fitCascade` (a shorthand; returns the `Cascade`).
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
 * Fit the two tables from `{stage0: {input, target}, stage1: {input, reference}, axis}`.
 * @param {{stage0: {input: Points; target: number[] | Float64Array}; stage1: {input: Points; reference: Points}; axis: number}} request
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
 * Fit `{stages: [{input, target}, {input, reference}, ...], interpolation: "cubic" | "linear"}`.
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
 * Fit F̂ to alignment data: `{method: "gp" | "ols", target?, order?, optimize?}`.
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
 * det G_opt over φz × φx, row-major with φz outer.
 * @param {OpsGeometry} geometry_js
 * @param {DeterminantGrid} grid
 * @returns {DeterminantMap}
 */
export function gainDeterminantMap(geometry_js, grid) {
    const ret = wasm.gainDeterminantMap(geometry_js, grid);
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
 * @param {{correct?: boolean} | undefined} options
 * @returns {Float64Array}
 */
export function hallAngle(d1, d2, teeth, options) {
    const ret = wasm.hallAngle(d1, d2, teeth, options);
    if (ret[2]) {
        throw takeFromExternrefTable0(ret[1]);
    }
    return takeFromExternrefTable0(ret[0]);
}

/**
 * The Lissajous-ellipse fit of the two Hall channels (offsets, amplitudes, phase error).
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
 * Per-tooth error of a Hall angle against a reference encoder (Figure C.4), motor-phase rad.
 * @param {number[] | Float64Array} hall_phi
 * @param {number[] | Float64Array} reference
 * @param {number} teeth
 * @param {{bins?: number} | undefined} options
 * @returns {ToothErrorStats}
 */
export function hallToothStats(hall_phi, reference, teeth, options) {
    const ret = wasm.hallToothStats(hall_phi, reference, teeth, options);
    if (ret[2]) {
        throw takeFromExternrefTable0(ret[1]);
    }
    return takeFromExternrefTable0(ret[0]);
}

/**
 * Validate a kernel spec and name every hyperparameter.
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
 * K(xa, xb) row-major (`xb` omitted: K(xa, xa) with white noise on its diagonal).
 * @param {KernelSpec} kernel
 * @param {Points} xa
 * @param {Points | undefined} xb
 * @returns {Float64Array}
 */
export function kernelMatrix(kernel, xa, xb) {
    const ret = wasm.kernelMatrix(kernel, xa, xb);
    if (ret[2]) {
        throw takeFromExternrefTable0(ret[1]);
    }
    return takeFromExternrefTable0(ret[0]);
}

/**
 * The page's kernel presets from the core, for `dims` input columns: `[{id, label, kernel,
 * noise, optimize, mean}]`; `cpa` is the CPA preset's stage-1 kernel for `axis` with `teeth`.
 * @param {{dims: number; teeth?: number; axis?: number}} options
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
 * The closed-form prior spectrum (Corollary 1) of a stationary kernel at `freqs`
 * (number[] for 1-D, rows for D dimensions).
 * @param {KernelSpec} kernel
 * @param {Points} freqs
 * @param {KernelPsdOptions | undefined} options
 * @returns {KernelPsdResult}
 */
export function kernelPsd(kernel, freqs, options) {
    const ret = wasm.kernelPsd(kernel, freqs, options);
    if (ret[2]) {
        throw takeFromExternrefTable0(ret[1]);
    }
    return takeFromExternrefTable0(ret[0]);
}

/**
 * Monte Carlo shard `firstRun .. firstRun + runs` of Case 2.1/2.2, single-threaded;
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
 * The default optical set-up (see `crate::ops::geometry` for every choice).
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
 * Trace at CPA orientation `phi = [φz, φx]` and PTB orientation `theta = [θz, θx]`.
 * @param {OpsGeometry} geometry_js
 * @param {[number, number]} phi
 * @param {[number, number]} theta
 * @returns {OpsForward}
 */
export function opsForward(geometry_js, phi, theta) {
    const ret = wasm.opsForward(geometry_js, phi, theta);
    if (ret[2]) {
        throw takeFromExternrefTable0(ret[1]);
    }
    return takeFromExternrefTable0(ret[0]);
}

/**
 * G_opt, det, cond and F_opt (when well conditioned) at φ*.
 * @param {OpsGeometry} geometry_js
 * @param {[number, number]} phi
 * @param {OpticalGainOptions | undefined} options
 * @returns {OpticalGain}
 */
export function opticalGain(geometry_js, phi, options) {
    const ret = wasm.opticalGain(geometry_js, phi, options);
    if (ret[2]) {
        throw takeFromExternrefTable0(ret[1]);
    }
    return takeFromExternrefTable0(ret[0]);
}

/**
 * Parse CSV text: `{columns, rows, data: {name: Float64Array}}`. `options.units` is one unit
 * for every column or `{column: unit}` (rad, mrad, urad, deg, arcsec; converted to radians);
 * `options.name` names the file in errors.
 * @param {string} text
 * @param {CsvOptions | undefined} options
 * @returns {CsvTable}
 */
export function parseCsv(text, options) {
    const ret = wasm.parseCsv(text, options);
    if (ret[2]) {
        throw takeFromExternrefTable0(ret[1]);
    }
    return takeFromExternrefTable0(ret[0]);
}

/**
 * scipy.signal.periodogram (window "boxcar" by default; `dx` or `fs` required).
 * @param {number[] | Float64Array} signal_values
 * @param {EstimatorOptions} options
 * @returns {Psd}
 */
export function periodogram(signal_values, options) {
    const ret = wasm.periodogram(signal_values, options);
    if (ret[2]) {
        throw takeFromExternrefTable0(ret[1]);
    }
    return takeFromExternrefTable0(ret[0]);
}

/**
 * Principal case "A" | "B" | "C" | "D" of thesis §4.3.2 with `n` samples.
 * @param {OpsGeometry} geometry_js
 * @param {string} _case
 * @param {number} n
 * @returns {PrincipalCase}
 */
export function principalCase(geometry_js, _case, n) {
    const ret = wasm.principalCase(geometry_js, _case, n);
    if (ret[2]) {
        throw takeFromExternrefTable0(ret[1]);
    }
    return takeFromExternrefTable0(ret[0]);
}

/**
 * Thesis Figure 4.10: aligned orientations, PTB perturbations, recorded readings.
 * @param {OpsGeometry} geometry_js
 * @param {AlignmentSpec} spec
 * @returns {AlignmentData}
 */
export function simulateAlignmentData(geometry_js, spec) {
    const ret = wasm.simulateAlignmentData(geometry_js, spec);
    if (ret[2]) {
        throw takeFromExternrefTable0(ret[1]);
    }
    return takeFromExternrefTable0(ret[0]);
}

/**
 * One simulated run of Case 2.1/2.2 (eq. 2.38): `{case, seed, n1?, run?}` →
 * `{d2: {y2, y3}, d1: {y1, y2}, rejections, truth: {y1, y3}}` (truth: the J grid and f_{1→3}).
 * @param {{case: "2.1" | "2.2"; seed: number; n1?: number; run?: number}} options
 * @returns {any}
 */
export function simulateCase2(options) {
    const ret = wasm.simulateCase2(options);
    if (ret[2]) {
        throw takeFromExternrefTable0(ret[1]);
    }
    return takeFromExternrefTable0(ret[0]);
}

/**
 * Simulate the §4.5.4 case: `{seed, teeth?: 4, n2?: 25, n1?: 6400}` → stage0 (PTB vs
 * theodolite), stage1 (CPA vs PTB) and heldOut (cell centres), each {truth, ptb, cpa,
 * theodolite} with row-major 2-column points (φ_z, φ_x) in radians.
 * @param {{seed: number; teeth?: number; n2?: number; n1?: number}} options
 * @returns {any}
 */
export function simulateCpa(options) {
    const ret = wasm.simulateCpa(options);
    if (ret[2]) {
        throw takeFromExternrefTable0(ret[1]);
    }
    return takeFromExternrefTable0(ret[0]);
}

/**
 * Closed-loop alignment driven by the true F_opt of the forward model (damped by 1e−3·σ_max
 * near the singular elevations).
 * @param {OpsGeometry} geometry_js
 * @param {ClosedLoopSpec} spec
 * @returns {ClosedLoopRun}
 */
export function simulateOpsClosedLoop(geometry_js, spec) {
    const ret = wasm.simulateOpsClosedLoop(geometry_js, spec);
    if (ret[2]) {
        throw takeFromExternrefTable0(ret[1]);
    }
    return takeFromExternrefTable0(ret[0]);
}

/**
 * Spatial → temporal (§3.4): `temporalPsd({freq, psd}, {speed})` (S_t(f) = S_x(f/v)/|v|), or
 * `temporalPsd(model, {trajectory, ...uncertaintyPsd options})` (Procedure 3).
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
 * `uncertaintyPsd(model | {cov}, grid, options)`.
 * @param {GpModel | {cov: Float64Array | number[] | number[][]}} source
 * @param {Points | undefined} grid
 * @param {UncertaintyPsdOptions | undefined} options
 * @returns {UncertaintyPsdResult}
 */
export function uncertaintyPsd(source, grid, options) {
    const ret = wasm.uncertaintyPsd(source, grid, options);
    if (ret[2]) {
        throw takeFromExternrefTable0(ret[1]);
    }
    return takeFromExternrefTable0(ret[0]);
}

/**
 * The crate version.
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
 * scipy.signal.welch (window "hann" by default; `dx` or `fs` required).
 * @param {number[] | Float64Array} signal_values
 * @param {EstimatorOptions} options
 * @returns {Psd}
 */
export function welch(signal_values, options) {
    const ret = wasm.welch(signal_values, options);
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
        __wbg_call_40b008ba32f73991: function() { return handleError(function (arg0, arg1) {
            const ret = arg0.call(arg1);
            return ret;
        }, arguments); },
        __wbg_call_a410eb4b59ed5965: function() { return handleError(function (arg0, arg1, arg2) {
            const ret = arg0.call(arg1, arg2);
            return ret;
        }, arguments); },
        __wbg_call_fc92fee6137d452d: function() { return handleError(function (arg0, arg1, arg2, arg3) {
            const ret = arg0.call(arg1, arg2, arg3);
            return ret;
        }, arguments); },
        __wbg_entries_7bb1459bd9b5c2b9: function(arg0) {
            const ret = Object.entries(arg0);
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
const StructuredGpFinalization = (typeof FinalizationRegistry === 'undefined')
    ? { register: () => {}, unregister: () => {} }
    : new FinalizationRegistry(ptr => wasm.__wbg_structuredgp_free(ptr, 1));

function addToExternrefTable0(obj) {
    const idx = wasm.__externref_table_alloc();
    wasm.__wbindgen_externrefs.set(idx, obj);
    return idx;
}

function getArrayF64FromWasm0(ptr, len) {
    ptr = ptr >>> 0;
    return getFloat64ArrayMemory0().subarray(ptr / 8, ptr / 8 + len);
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
