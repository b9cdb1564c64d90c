//! `shearband preset`: print a preset as a TOML case file to start from.

use crate::cmd::case::{load, CaseArgs};
use crate::exit::{Exit, Fail};
use shearband_cli::case::CaseFile;
use shearband_core::presets;

/// The arguments of `preset`.
#[derive(clap::Args)]
pub struct Args {
    /// The preset and the options to apply (as for `run`).
    #[command(flatten)]
    case: CaseArgs,
}

/// Print the preset with its options applied.
pub fn exec(args: Args) -> Result<Exit, Fail> {
    let case = args.case;
    if !presets::NAMES.contains(&case.case.as_str()) {
        return Err(Fail::input(format!(
            "unknown preset `{}`: the presets are {}",
            case.case,
            presets::NAMES.join(", ")
        )));
    }
    let (name, scene) = load(&case)?;
    say_raw!("# shearband case file: preset `{name}`\n# lengths in mm, times in us, velocities in m/s, material in SI\n{}", CaseFile::from(scene.spec()).to_toml());
    Ok(Exit::Done)
}
