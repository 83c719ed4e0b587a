//! One typed error for every PETSc call, carrying PETSc's own message.
use super::ffi;
use std::ffi::CStr;
use std::fmt;

/// A failed PETSc call: the raw error code and PETSc's message for it.
#[derive(Debug, Clone)]
pub struct PetscError {
    pub code: i32,
    pub message: String,
}

impl fmt::Display for PetscError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "PETSc error {}: {}", self.code, self.message)
    }
}

impl std::error::Error for PetscError {}

pub type Result<T> = std::result::Result<T, PetscError>;

/// Turns a PETSc return code into `Result`; the message is PETSc's most specific one.
#[inline]
pub fn check(ierr: ffi::PetscErrorCode) -> Result<()> {
    if ierr == 0 {
        return Ok(());
    }
    Err(PetscError { code: ierr, message: message_for(ierr) })
}

fn message_for(ierr: ffi::PetscErrorCode) -> String {
    let mut text: *const std::os::raw::c_char = std::ptr::null();
    let mut specific: *mut std::os::raw::c_char = std::ptr::null_mut();
    // SAFETY: PetscErrorMessage only writes the two out-pointers (to static strings).
    let ok = unsafe { ffi::PetscErrorMessage(ierr, &mut text, &mut specific) } == 0;
    let read = |p: *const std::os::raw::c_char| {
        // SAFETY: a non-null pointer from PetscErrorMessage is a static NUL-terminated string.
        (!p.is_null()).then(|| unsafe { CStr::from_ptr(p) }.to_string_lossy().trim().to_string())
    };
    let generic = if ok { read(text) } else { None };
    let detail = if ok { read(specific) } else { None };
    match (generic, detail) {
        (Some(g), Some(d)) if !d.is_empty() => format!("{g}: {d}"),
        (Some(g), _) => g,
        (None, Some(d)) => d,
        (None, None) => "unknown error".to_string(),
    }
}

/// Raises a PETSc error from Rust (used by callbacks): records `msg` as PETSc's message and
/// returns the code PETSc expects the callback to return.
pub fn raise(code: i32, msg: &str) -> ffi::PetscErrorCode {
    let c = std::ffi::CString::new(msg.replace('%', "%%").replace('\0', " ")).unwrap_or_default();
    let func = c"rmt-petsc callback";
    let file = c"rust";
    // SAFETY: all strings are valid NUL-terminated C strings; the format string has no directives
    // left (percent signs are escaped).
    unsafe {
        ffi::PetscError(
            super::comm_self().raw(),
            line!() as i32,
            func.as_ptr(),
            file.as_ptr(),
            code,
            ffi::PETSC_ERROR_INITIAL,
            c.as_ptr(),
        )
    }
}

/// The message a panic carried (`panic!` with a literal or a formatted string), for the error
/// that replaces it where it must not unwind further.
pub fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into())
}
