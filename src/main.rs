fn main() -> std::process::ExitCode {
    // Before any thread exists (it sets an environment variable).
    taut::engine::gpu::quiet_display_probing();
    taut::cli::main()
}
