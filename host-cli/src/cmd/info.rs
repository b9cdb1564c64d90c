//! `shearband info`: summarise an MCAP log.

use crate::exit::{Exit, Fail};
use std::path::PathBuf;

/// The arguments of `info`.
#[derive(clap::Args)]
pub struct Args {
    /// The .mcap file.
    file: PathBuf,
}

/// Print the log's case, channels, duration and outcome.
pub fn exec(args: Args) -> Result<Exit, Fail> {
    let file = args.file;
    let text = shearband_cli::outputs::log::info(&file)
        .map_err(|e| Fail::input(format!("{}: {e}", file.display())))?;
    say_raw!("{text}");
    Ok(Exit::Done)
}
