fn main() -> std::process::ExitCode {
    taut::cli::main()
}
