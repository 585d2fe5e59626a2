//! `servogp explain` (being written).

use std::process::ExitCode;

use clap::Args;

use super::controller_args::{ControllerArgs, OutputArgs};

#[derive(Debug, Args)]
pub struct ExplainArgs {
    #[command(flatten)]
    controller: ControllerArgs,
    #[command(flatten)]
    output: OutputArgs,
}

pub fn run(a: ExplainArgs) -> anyhow::Result<ExitCode> {
    let _ = (&a.controller, &a.output);
    anyhow::bail!("servogp explain is being written")
}
