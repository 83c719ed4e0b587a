//! MPI first, PETSc second; torn down in reverse order.
use super::{check, cstr, ffi, Result};
use std::os::raw::{c_char, c_int};

/// Owns the MPI universe and PETSc's initialisation. Drop order is PETSc, then MPI.
pub struct Runtime {
    petsc_initialized: bool,
    // Declared last so that it is dropped last: MPI_Finalize after PetscFinalize.
    universe: mpi::environment::Universe,
}

impl Runtime {
    /// Starts MPI, then PETSc with `petsc_args` (command-line PETSc options; `argv[0]` first).
    /// PETSc errors are returned, not printed: PETSc's error handler is replaced by the
    /// "return" handler so that [`check`] carries the message to the caller.
    pub fn init(petsc_args: &[String]) -> std::result::Result<Self, String> {
        let universe = mpi::initialize().ok_or("MPI was already initialised")?;
        // PETSc keeps argc/argv for the whole run: give it leaked copies.
        let argv: Vec<*mut c_char> = petsc_args
            .iter()
            .map(|a| cstr(a).into_raw())
            .chain(std::iter::once(std::ptr::null_mut()))
            .collect();
        let argv: &'static mut [*mut c_char] = Box::leak(argv.into_boxed_slice());
        let argc: &'static mut c_int = Box::leak(Box::new(petsc_args.len() as c_int));
        let mut argv_ptr: *mut *mut c_char = argv.as_mut_ptr();
        // SAFETY: argc/argv live forever (leaked above) and argv is NULL-terminated; no options
        // file, no help text.
        let ierr = unsafe { ffi::PetscInitialize(argc, &mut argv_ptr, std::ptr::null(), std::ptr::null()) };
        check(ierr).map_err(|e| format!("PetscInitialize failed: {e}"))?;
        // SAFETY: the return handler only returns the code; messages stay retrievable.
        let ierr =
            unsafe { ffi::PetscPushErrorHandler(Some(ffi::PetscReturnErrorHandler), std::ptr::null_mut()) };
        check(ierr).map_err(|e| e.to_string())?;
        abort_all_on_panic(&universe);
        Ok(Runtime { petsc_initialized: true, universe })
    }

    pub fn world(&self) -> mpi::topology::SimpleCommunicator {
        use mpi::topology::Communicator;
        self.universe.world().duplicate()
    }
}

/// On several ranks, a panic on one of them ends them all (`MPI_Abort`), after printing what
/// panicked and where: the panicking rank cannot finish on its own (closing a parallel HDF5
/// file or destroying a solver is collective) and the others wait in their next collective call
/// for ever; `catch_unwind` in the callbacks and in `run` would otherwise turn the panic into an
/// error on that rank alone. On one rank a panic stays an error that `summary.json` records.
fn abort_all_on_panic(universe: &mpi::environment::Universe) {
    use mpi::topology::Communicator;
    let world = universe.world();
    let (rank, size) = (world.rank(), world.size());
    if size == 1 {
        return;
    }
    std::panic::set_hook(Box::new(move |info| {
        use std::io::Write;
        let msg = super::panic_message(info.payload());
        let at = info.location().map(|l| format!(" at {}:{}", l.file(), l.line())).unwrap_or_default();
        eprintln!(
            "error: internal error (panic) on rank {rank} of {size}: {msg}{at}; every rank is stopped (MPI_Abort)"
        );
        let _ = std::io::stderr().flush();
        // SAFETY: MPI is initialised (the universe outlives every PETSc object and this hook
        // runs before any unwinding); MPI_Abort does not return.
        unsafe {
            mpi::ffi::MPI_Abort(mpi::ffi::RSMPI_COMM_WORLD, 1);
        }
    }));
}

impl Drop for Runtime {
    fn drop(&mut self) {
        if self.petsc_initialized {
            // SAFETY: every PETSc object is owned by a wrapper that borrows nothing from here
            // and has been dropped before the runtime (it is created first, dropped last).
            unsafe {
                // the handler pushed in init, given back (else -malloc_dump reports its 32 bytes)
                ffi::PetscPopErrorHandler();
                ffi::PetscFinalize();
            }
        }
    }
}

/// Sets `-name value` in PETSc's options database unless it already holds `-name` (from the
/// command line or `PETSC_OPTIONS`), so those override the case file. `value` empty means a
/// flag. The check does not mark the option used (`PetscOptionsHasName` would), so an option
/// given on the command line and in the case file is still reported when no object reads it.
pub fn options_set_default(name: &str, value: &str) -> Result<()> {
    if options_present(name)? {
        return Ok(());
    }
    let n = cstr(name);
    let v = cstr(value);
    let vp = if value.is_empty() { std::ptr::null() } else { v.as_ptr() };
    // SAFETY: valid C strings; NULL options object means the global database.
    unsafe { check(ffi::PetscOptionsSetValue(std::ptr::null_mut(), n.as_ptr(), vp)) }
}

/// Whether option `-name` (with or without the `-`) is in PETSc's options database, without
/// marking it used: either an object has read it already, or it is among the unused ones.
pub fn options_present(name: &str) -> Result<bool> {
    let bare = name.trim_start_matches('-');
    // PetscOptionsUsed takes the name without its `-` (with it, the answer is always false)
    let n = cstr(bare);
    let mut used: ffi::PetscBool = 0;
    // SAFETY: a valid C string; NULL options object means the global database.
    unsafe { check(ffi::PetscOptionsUsed(std::ptr::null_mut(), n.as_ptr(), &mut used))? };
    if used != 0 {
        return Ok(true);
    }
    Ok(options_unused()?.iter().any(|(k, _)| k.eq_ignore_ascii_case(bare)))
}

/// The arguments PETSc was initialised with, without `argv[0]`: the command line's PETSc
/// options and their values, as [`Runtime::init`] handed them over.
pub fn initial_args() -> Result<Vec<String>> {
    let mut argc: c_int = 0;
    let mut argv: *mut *mut c_char = std::ptr::null_mut();
    // SAFETY: PETSc writes its saved argc/argv (the leaked copies of Runtime::init).
    unsafe { check(ffi::PetscGetArgs(&mut argc, &mut argv))? };
    if argv.is_null() {
        return Ok(Vec::new());
    }
    Ok((1..argc.max(0) as usize)
        .filter_map(|i| {
            // SAFETY: argv holds argc entries (NULL-terminated); each non-null one is a C string.
            let a = unsafe { *argv.add(i) };
            (!a.is_null()).then(|| unsafe { std::ffi::CStr::from_ptr(a) }.to_string_lossy().into_owned())
        })
        .collect())
}

/// Value of option `-name` if set (empty string for a flag).
pub fn options_value(name: &str) -> Result<Option<String>> {
    let n = cstr(name);
    let mut buf = vec![0 as c_char; 4096];
    let mut set: ffi::PetscBool = 0;
    // SAFETY: the buffer length is passed; PETSc NUL-terminates.
    unsafe {
        check(ffi::PetscOptionsGetString(
            std::ptr::null_mut(),
            std::ptr::null(),
            n.as_ptr(),
            buf.as_mut_ptr(),
            buf.len(),
            &mut set,
        ))?;
    }
    if set == 0 {
        return Ok(None);
    }
    // SAFETY: PETSc NUL-terminated the string within the buffer (zero-filled besides).
    let s = unsafe { std::ffi::CStr::from_ptr(buf.as_ptr()) };
    Ok(Some(s.to_string_lossy().into_owned()))
}

/// Options in PETSc's database that no object has queried yet: `(name without '-', value)`.
pub fn options_unused() -> Result<Vec<(String, Option<String>)>> {
    let mut n: ffi::PetscInt = 0;
    let (mut names, mut values): (*mut *mut c_char, *mut *mut c_char) =
        (std::ptr::null_mut(), std::ptr::null_mut());
    let mut out = Vec::new();
    // SAFETY: PETSc allocates both arrays of `n` strings; they are read, then given back.
    unsafe {
        check(ffi::PetscOptionsLeftGet(std::ptr::null_mut(), &mut n, &mut names, &mut values))?;
        for i in 0..n as usize {
            let name = std::ffi::CStr::from_ptr(*names.add(i)).to_string_lossy();
            let v = *values.add(i);
            let value = (!v.is_null()).then(|| std::ffi::CStr::from_ptr(v).to_string_lossy().into_owned());
            out.push((name.trim_start_matches('-').to_string(), value));
        }
        check(ffi::PetscOptionsLeftRestore(std::ptr::null_mut(), &mut n, &mut names, &mut values))?;
    }
    Ok(out)
}
