//! The crate's error: bad input is told apart from a failed run (different exit codes).
use crate::case::CaseError;
use crate::petsc::PetscError;
use std::fmt;

#[derive(Debug)]
pub enum Error {
    /// The case file or the command line is invalid (exit code 2).
    Input(String),
    /// PETSc failed (exit code 1).
    Petsc(PetscError),
    /// Output could not be written (exit code 1).
    Io(String),
    /// The run started but could not finish (exit code 1).
    Run(String),
}

impl Error {
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Input(_) => 2,
            _ => 1,
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Input(m) | Error::Io(m) | Error::Run(m) => f.write_str(m),
            Error::Petsc(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for Error {}

impl From<PetscError> for Error {
    fn from(e: PetscError) -> Self {
        Error::Petsc(e)
    }
}

impl From<CaseError> for Error {
    fn from(e: CaseError) -> Self {
        Error::Input(e.to_string())
    }
}
