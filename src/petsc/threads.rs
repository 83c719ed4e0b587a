//! Thread counts of the threaded libraries loaded with PETSc: OpenBLAS (the BLAS and LAPACK of
//! MUMPS and PETSc when Debian's alternatives select it) and the OpenMP runtime (loaded through
//! CHOLMOD and SuperLU_DIST).
//!
//! Both read their environment variables (`OPENBLAS_NUM_THREADS`, `OMP_NUM_THREADS`) when they
//! are loaded, before `main` runs, so a variable set by `main` reaches only the child processes;
//! in this process their own setters are called, looked up by name among the loaded objects
//! (absent, for example, under the reference BLAS, which has no threads).
use std::ffi::CStr;
use std::os::raw::c_int;

/// The address of the function `name` in the objects loaded at start-up, if one defines it.
fn lookup(name: &CStr) -> Option<*mut libc::c_void> {
    // SAFETY: RTLD_DEFAULT searches the global scope of the process; `name` is NUL-terminated.
    let f = unsafe { libc::dlsym(libc::RTLD_DEFAULT, name.as_ptr()) };
    (!f.is_null()).then_some(f)
}

/// Calls `void name(int n)` if it is loaded; returns whether it was.
fn call_setter(name: &CStr, n: i32) -> bool {
    let Some(f) = lookup(name) else { return false };
    // SAFETY: both names used here are `void f(int)`: openblas_set_num_threads (OpenBLAS's
    // cblas.h) and omp_set_num_threads (omp.h).
    let f: extern "C" fn(c_int) = unsafe { std::mem::transmute(f) };
    f(n);
    true
}

/// `openblas_set_num_threads(n)` if OpenBLAS is loaded; returns whether it is.
pub fn set_openblas_threads(n: i32) -> bool {
    call_setter(c"openblas_set_num_threads", n)
}

/// `omp_set_num_threads(n)` if an OpenMP runtime is loaded; returns whether one is.
pub fn set_omp_threads(n: i32) -> bool {
    call_setter(c"omp_set_num_threads", n)
}

/// `openblas_get_num_threads()`: the threads OpenBLAS computes with, `None` without OpenBLAS.
pub fn openblas_threads() -> Option<i32> {
    let f = lookup(c"openblas_get_num_threads")?;
    // SAFETY: openblas_get_num_threads is `int f(void)` (OpenBLAS's cblas.h).
    let f: extern "C" fn() -> c_int = unsafe { std::mem::transmute(f) };
    Some(f())
}
