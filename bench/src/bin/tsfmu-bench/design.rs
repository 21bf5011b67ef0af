use crate::{Ctx, Section};
use anyhow::Result;

#[derive(clap::Args)]
pub struct Args {}

pub fn run(_ctx: &Ctx, _a: &Args) -> Result<Section> {
    anyhow::bail!("design: not yet")
}
