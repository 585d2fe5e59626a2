//! `servogp tree` (being written).

use std::process::ExitCode;

use clap::Args;

use super::controller_args::{ControllerArgs, OutputArgs};

#[derive(Debug, Args)]
pub struct TreeArgs {
    #[command(flatten)]
    controller: ControllerArgs,
    #[command(flatten)]
    output: OutputArgs,
}

pub fn run(a: TreeArgs) -> anyhow::Result<ExitCode> {
    let _ = (&a.controller, &a.output);
    anyhow::bail!("servogp tree is being written")
}
