//! Subcommands.

mod demo;
mod fit;
mod io;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(name = "cascal", version, about = "Cascaded Gaussian-process calibration of precision position sensors")]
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
}

pub fn run() -> i32 {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Fit(a) => fit::fit(a),
        Command::Predict(a) => fit::predict(a),
        Command::Demo(a) => demo::demo(a),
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
