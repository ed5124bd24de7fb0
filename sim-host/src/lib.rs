//! placeholder
pub mod cli {
    //! placeholder
    /// placeholder
    pub fn main() -> std::process::ExitCode {
        std::process::ExitCode::SUCCESS
    }
}
