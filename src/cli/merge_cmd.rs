//! `gpuevo merge RUN... [--out DIR]`: finished runs into one summary table
//! (`protocol::merge`).

use anyhow::Result;

use super::args::MergeArgs;
use crate::protocol::merge;

pub fn run(a: MergeArgs) -> Result<()> {
    // every folder is checked before anything is written
    let runs = merge::read_runs(&a.runs)?;
    if let Some(out) = &a.out {
        merge::write(out, &runs)?;
        eprintln!(
            "merged {} run{} ({} rows) into {}",
            runs.len(),
            if runs.len() == 1 { "" } else { "s" },
            runs.iter().map(|r| r.rows.len()).sum::<usize>(),
            out.join(merge::CSV).display()
        );
    }
    outln!("{}", merge::markdown(&runs));
    Ok(())
}
