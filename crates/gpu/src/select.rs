//! Which backend runs a study: `auto`, `gpu` or `cpu`, and the one-line
//! notice that says what was chosen and why.

use crate::{GpuBackend, OpenError};
use taut_core::engine::cpu::CpuBackend;
use taut_core::engine::Backend;
use taut_core::study::Study;

/// Which backend a run asks for (the command line's `--backend`,
/// `src/cli/args.rs`; the Python module's `backend=`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BackendChoice {
    /// A hardware GPU when wgpu finds one (and the study fits the kernel), else the CPU.
    Auto,
    /// wgpu compute shaders in f32, software renderers (lavapipe) included; an error when no adapter exists.
    Gpu,
    /// f64 on all cores (rayon): the reference.
    Cpu,
}

/// Picks the backend for `study`, printing one line about the choice
/// (unless `quiet`). Only `--backend gpu` with no usable adapter fails.
pub fn select_backend(
    choice: BackendChoice,
    study: &Study,
    threads: usize,
    quiet: bool,
) -> Result<Box<dyn Backend>, OpenError> {
    let cpu = || -> Box<dyn Backend> { Box::new(CpuBackend { threads }) };
    if choice == BackendChoice::Cpu {
        return Ok(cpu());
    }
    if let Err(why) = GpuBackend::supports(study) {
        if !quiet {
            eprintln!(
                "notice: the GPU kernel cannot evaluate this study ({why}); running on the CPU"
            );
        }
        return Ok(cpu());
    }
    // `auto` never takes a software renderer: it runs on the same cores as
    // the CPU engine, several times slower (lavapipe: 7.3 s against 1.6 s
    // for the 4096² Fig. 3 study on 2 cores).
    match GpuBackend::open_with(choice == BackendChoice::Gpu) {
        Ok(g) => {
            if let Err(why) = g.fits(study) {
                if !quiet {
                    eprintln!("notice: the GPU cannot take this study ({why}); running on the CPU");
                }
                return Ok(cpu());
            }
            if !quiet {
                eprintln!("using GPU adapter {}", g.adapter());
            }
            Ok(Box::new(g))
        }
        Err(e @ OpenError::SoftwareOnly(_)) if choice == BackendChoice::Auto => {
            if !quiet {
                eprintln!("notice: {e}; running on the CPU engine, which is faster (--backend gpu uses it anyway)");
            }
            Ok(cpu())
        }
        Err(e) if choice == BackendChoice::Auto => {
            if !quiet {
                eprintln!("notice: {e}; running on the CPU");
            }
            Ok(cpu())
        }
        Err(e) => Err(e),
    }
}
