//! `servogp track` (being written).

use std::process::ExitCode;

use clap::Args;

use super::controller_args::{ControllerArgs, OutputArgs};

#[derive(Debug, Args)]
pub struct TrackArgs {
    #[command(flatten)]
    controller: ControllerArgs,
    #[command(flatten)]
    output: OutputArgs,
}

pub fn run(a: TrackArgs) -> anyhow::Result<ExitCode> {
    let _ = (&a.controller, &a.output);
    anyhow::bail!("servogp track is being written")
}
