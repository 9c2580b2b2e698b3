//! Subcommands.

mod budget;
mod cascade;
mod demo;
mod export;
mod fit;
mod io;
mod mc;
mod ops;
mod plan;
mod psd;
mod report;
mod sweeps;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "cascal",
    version,
    about = "Cascaded Gaussian-process calibration of precision position sensors"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Fit a GP to columns of a CSV file and write the model file (JSON).
    Fit(fit::FitArgs),
    /// Predict with a saved model at the inputs of a CSV file; writes CSV.
    Predict(fit::PredictArgs),
    /// Fit the bundled demo calibration and print a summary.
    Demo(demo::DemoArgs),
    /// Fit a cascade from CSV files and a JSON spec; writes the cascade file (JSON).
    Cascade(cascade::CascadeArgs),
    /// The thesis Chapter 2 Monte Carlo (Case 2.1 / 2.2); progress on stderr, summary on stdout.
    Mc(mc::McArgs),
    /// Join the result files of `cascal mc --shard k/n` into the unsplit result (bit for bit).
    Merge(mc::MergeArgs),
    /// A PSD from a JSON spec: prior kernel spectrum, welch/periodogram of a signal, or a model's uncertainty PSD (Chapter 3).
    Psd(psd::PsdArgs),
    /// A dynamic error budget (thesis eq. 3.1–3.3) from a JSON spec; writes JSON or CSV.
    Budget(budget::BudgetArgs),
    /// Plan where to measure next (greedy / equidistant / random designs) from a JSON request.
    Plan(plan::PlanArgs),
    /// OPS optical kinematics (thesis §4.3–4.4, App. D): geometry, forward, gain-map, dataset, fit.
    Ops(ops::OpsArgs),
    /// A deployable correction of a model or cascade file (trig polynomial or lookup table) as JSON, CSV or a C header.
    Export(export::ExportArgs),
    /// A calibration report (self-contained HTML) of model or cascade files and their data files.
    Report(report::ReportArgs),
    /// Calibrate bidirectional sweeps of a CSV record: directions found, samples at rest left out, maps pooled / per direction / with direction as input compared by cross-validation.
    Sweeps(sweeps::SweepsArgs),
}

pub fn run() -> i32 {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Fit(a) => fit::fit(a),
        Command::Predict(a) => fit::predict(a),
        Command::Demo(a) => demo::demo(a),
        Command::Cascade(a) => cascade::cascade(a),
        Command::Mc(a) => mc::mc(a),
        Command::Merge(a) => mc::merge(a),
        Command::Psd(a) => psd::psd(a),
        Command::Budget(a) => budget::budget(a),
        Command::Ops(a) => ops::ops(a),
        Command::Plan(a) => plan::plan(a),
        Command::Export(a) => export::export(a),
        Command::Report(a) => report::report(a),
        Command::Sweeps(a) => sweeps::sweeps(a),
    };
    match result {
        Ok(summary) => {
            println!("{summary}");
            0
        }
        Err(message) => {
            eprintln!("cascal: error: {message}");
            1
        }
    }
}
