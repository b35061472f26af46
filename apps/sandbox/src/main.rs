//! The `sandbox` binary: see [`sandbox::cli`].

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    std::process::exit(sandbox::cli::main(&args));
}
