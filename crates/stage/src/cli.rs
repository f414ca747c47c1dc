//! Every binary's main: a rayon pool of the requested size, the error chain printed and
//! mapped to an exit code, and the build stamp that every provenance file records.

/// The commit the running program was built from, recorded beside `CODE_VERSION` in every
/// output's provenance: 12 hex digits, "-dirty" if tracked files outside `results/`
/// differed from it, "unknown" outside a git checkout. The binaries stamp it (the `cli`
/// crate's `build.rs`) and hand it over in [`run_cli`]; a library caller that never did
/// (a test) records [`UNSTAMPED`]. Stamped only into the binaries so that a commit does not
/// recompile the libraries. Not part of any input hash: a run resumed, or an output kept as
/// current, by a later commit of the same model version stays valid; its provenance then
/// names the commit that wrote it.
pub fn build_commit() -> &'static str {
    BUILD_COMMIT.get().copied().unwrap_or(UNSTAMPED)
}

/// [`build_commit`] of a caller that is not one of the binaries.
pub const UNSTAMPED: &str = "unknown (library call, not a stamped binary)";

static BUILD_COMMIT: std::sync::OnceLock<&'static str> = std::sync::OnceLock::new();

/// Run a command-line body inside a rayon pool of `threads` workers (default: all cores)
/// and map its result to an exit code, printing the error chain; `build_commit` is the
/// binary's stamp ([`build_commit`]). Running inside the pool keeps the step loop on a
/// worker thread: with one thread, parallel iterators then run inline instead of waking
/// another thread at every call. Shared by every binary.
pub fn run_cli<F>(
    threads: Option<usize>,
    build_commit: &'static str,
    body: F,
) -> std::process::ExitCode
where
    F: FnOnce() -> anyhow::Result<()> + Send,
{
    let _ = BUILD_COMMIT.set(build_commit);
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(t) = threads {
        if t == 0 {
            eprintln!("error: --threads must be >= 1");
            return std::process::ExitCode::from(2);
        }
        builder = builder.num_threads(t);
    }
    let pool = match builder.build() {
        Ok(p) => p,
        Err(e) => {
            eprintln!("error: cannot start the thread pool: {e}");
            return std::process::ExitCode::FAILURE;
        }
    };
    match pool.install(body) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
