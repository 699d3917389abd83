//! The FMI 2.0 co-simulation C interface, with the standard's own names (`fmi2Functions.h`,
//! `fmi2FunctionTypes.h`, `fmi2TypesPlatform.h`: `fmi2Real` is `double`, `fmi2Integer` and
//! `fmi2Boolean` are `int`, `fmi2ValueReference` is `unsigned int`, `fmi2Status` an `int` enum).
//!
//! Each function only translates between C and [`Instance`]; its body runs under
//! [`std::panic::catch_unwind`], so an internal error becomes `fmi2Error` with a logged reason and
//! the instance is marked failed, and the host process goes on. Reasons go to the master's logger
//! as its format string with every `%` doubled (a format that takes no argument).
#![allow(unsafe_code, reason = "the C interface of the FMI standard: raw pointers from the master")]
#![allow(non_snake_case, reason = "the standard's function names")]
#![allow(clippy::missing_safety_doc, reason = "the FMI standard states each function's contract")]

use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};

use super::instance::{resource_dir, FmuError, Instance, Phase};
use super::variables::Value;

type Fmi2Status = c_int;
const OK: Fmi2Status = 0;
const WARNING: Fmi2Status = 1;
const ERROR: Fmi2Status = 3;

/// `fmi2CoSimulation` of `fmi2Type`.
const CO_SIMULATION: c_int = 1;
/// `fmi2LastSuccessfulTime` of `fmi2StatusKind`.
const LAST_SUCCESSFUL_TIME: c_int = 2;
/// `fmi2Terminated` of `fmi2StatusKind`.
const TERMINATED: c_int = 3;

type Logger = Option<unsafe extern "C" fn(*mut c_void, *const c_char, Fmi2Status, *const c_char, *const c_char, ...)>;

/// `fmi2CallbackFunctions`.
#[repr(C)]
pub struct CallbackFunctions {
    logger: Logger,
    allocate_memory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    free_memory: Option<unsafe extern "C" fn(*mut c_void)>,
    step_finished: Option<unsafe extern "C" fn(*mut c_void, Fmi2Status)>,
    component_environment: *mut c_void,
}

/// What `fmi2Component` points at.
struct Component {
    instance: Instance,
    name: CString,
    logger: Logger,
    environment: *mut c_void,
    logging_on: bool,
}

fn c_string(s: &str) -> CString {
    CString::new(s.replace('\0', " ")).unwrap_or_default()
}

fn log_to(logger: Logger, environment: *mut c_void, name: &CStr, status: Fmi2Status, category: &str, message: &str) {
    if let Some(log) = logger {
        // The message is the logger's format, with no argument: every `%` doubled, so a master
        // that formats it (as printf) prints it as written, and one that does not (FMPy) reads it.
        let (category, message) = (c_string(category), c_string(&message.replace('%', "%%")));
        // SAFETY: the master's logger, called as fmi2CallbackLogger with a format that takes no
        // argument; every pointer lives through the call.
        unsafe { log(environment, name.as_ptr(), status, category.as_ptr(), message.as_ptr()) };
    }
}

impl Component {
    fn log(&self, status: Fmi2Status, category: &str, message: &str) {
        if status >= WARNING || self.logging_on {
            log_to(self.logger, self.environment, &self.name, status, category, message);
        }
    }
}

fn panic_text(p: &(dyn std::any::Any + Send)) -> String {
    p.downcast_ref::<&str>()
        .map(|s| (*s).to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_default()
}

/// Runs `f` on the component `c` points at, guarded: its error is logged and becomes `fmi2Error`,
/// as does a panic (which also marks the instance failed).
fn guarded(c: *mut c_void, function: &str, f: impl FnOnce(&mut Component) -> Result<(), FmuError>) -> Fmi2Status {
    if c.is_null() {
        return ERROR;
    }
    let comp = c.cast::<Component>();
    // SAFETY: `c` is a component fmi2Instantiate returned and fmi2FreeInstance has not freed (the
    // master's contract); the standard forbids calls on one instance from two threads at once.
    let outcome = catch_unwind(AssertUnwindSafe(|| f(unsafe { &mut *comp })));
    // SAFETY: as above; the closure's borrow has ended.
    let comp = unsafe { &mut *comp };
    match outcome {
        Ok(Ok(())) => OK,
        Ok(Err(e)) => {
            comp.log(ERROR, "logStatusError", &format!("{function}: {e}"));
            ERROR
        }
        Err(p) => {
            comp.instance.fail();
            comp.log(
                ERROR,
                "logStatusError",
                &format!(
                    "{function}: internal error (a panic: {}); the instance is failed: reset or free it",
                    panic_text(&*p)
                ),
            );
            ERROR
        }
    }
}

/// The `n` values at `p` (none when `n` is 0; an error for a null pointer otherwise).
unsafe fn slice<'a, T>(p: *const T, n: usize, what: &str) -> Result<&'a [T], FmuError> {
    if n == 0 {
        return Ok(&[]);
    }
    if p.is_null() {
        return Err(FmuError(format!("{what} is a null pointer for {n} values")));
    }
    // SAFETY: the master passes `n` values at `p` (the standard's contract for vr[] and value[]).
    Ok(unsafe { std::slice::from_raw_parts(p, n) })
}

unsafe fn slice_mut<'a, T>(p: *mut T, n: usize, what: &str) -> Result<&'a mut [T], FmuError> {
    if n == 0 {
        return Ok(&mut []);
    }
    if p.is_null() {
        return Err(FmuError(format!("{what} is a null pointer for {n} values")));
    }
    // SAFETY: as `slice`, for the values the FMU writes.
    Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Instantiate(
    instance_name: *const c_char,
    fmu_type: c_int,
    fmu_guid: *const c_char,
    resource_location: *const c_char,
    functions: *const CallbackFunctions,
    _visible: c_int,
    logging_on: c_int,
) -> *mut c_void {
    let made = catch_unwind(|| {
        // SAFETY: the master's callbacks struct, read once and copied (it need not outlive the call).
        let (logger, environment) = match unsafe { functions.as_ref() } {
            Some(f) => (f.logger, f.component_environment),
            None => (None, std::ptr::null_mut()),
        };
        let text = |p: *const c_char| {
            // SAFETY: a NUL-terminated string from the master, or null.
            (!p.is_null()).then(|| unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned())
        };
        let name = c_string(&text(instance_name).unwrap_or_default());
        let fail = |msg: String| {
            log_to(logger, environment, &name, ERROR, "logStatusError", &format!("fmi2Instantiate: {msg}"));
            std::ptr::null_mut()
        };
        if fmu_type != CO_SIMULATION {
            return fail("this FMU is for co-simulation only (fmi2CoSimulation), not model exchange".into());
        }
        let Some(location) = text(resource_location) else {
            return fail("no resource location was given: the FMU's scenario is in its resources/".into());
        };
        let made = resource_dir(&location).and_then(|dir| Instance::new(&dir, &text(fmu_guid).unwrap_or_default()));
        match made {
            Ok(instance) => {
                let c = Component { instance, name, logger, environment, logging_on: logging_on != 0 };
                c.log(OK, "logAll", "instantiated");
                Box::into_raw(Box::new(c)).cast::<c_void>()
            }
            Err(e) => fail(e.0),
        }
    });
    made.unwrap_or(std::ptr::null_mut())
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeInstance(c: *mut c_void) {
    if !c.is_null() {
        // SAFETY: a component fmi2Instantiate made with Box::into_raw, freed once (the master's contract).
        let _ = catch_unwind(|| drop(unsafe { Box::from_raw(c.cast::<Component>()) }));
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: *mut c_void,
    logging_on: c_int,
    _n: usize,
    _categories: *const *const c_char,
) -> Fmi2Status {
    guarded(c, "fmi2SetDebugLogging", |comp| {
        comp.logging_on = logging_on != 0;
        Ok(())
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: *mut c_void,
    _tolerance_defined: c_int,
    _tolerance: f64,
    start_time: f64,
    stop_time_defined: c_int,
    stop_time: f64,
) -> Fmi2Status {
    guarded(c, "fmi2SetupExperiment", |comp| {
        comp.instance.setup_experiment(start_time, (stop_time_defined != 0).then_some(stop_time))
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: *mut c_void) -> Fmi2Status {
    guarded(c, "fmi2EnterInitializationMode", |comp| comp.instance.enter_initialization())
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: *mut c_void) -> Fmi2Status {
    guarded(c, "fmi2ExitInitializationMode", |comp| comp.instance.exit_initialization())
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Terminate(c: *mut c_void) -> Fmi2Status {
    guarded(c, "fmi2Terminate", |comp| comp.instance.terminate())
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Reset(c: *mut c_void) -> Fmi2Status {
    guarded(c, "fmi2Reset", |comp| {
        comp.instance.reset();
        Ok(())
    })
}

/// Reads `n` variables into `value`, each converted by `take` (which refuses another type).
unsafe fn get_values<T>(
    c: *mut c_void,
    function: &str,
    vr: *const u32,
    n: usize,
    value: *mut T,
    take: fn(Value) -> Option<T>,
) -> Fmi2Status {
    guarded(c, function, |comp| {
        // SAFETY: the master's arrays of `n` entries.
        let (vr, out) = unsafe { (slice(vr, n, "vr")?, slice_mut(value, n, "value")?) };
        for (r, o) in vr.iter().zip(out.iter_mut()) {
            let v = comp.instance.get(*r)?;
            *o = take(v).ok_or_else(|| FmuError(format!("the value reference {r} is not of this type ({v:?})")))?;
        }
        Ok(())
    })
}

/// Sets `n` variables from `value`, each made a [`Value`] by `make`.
unsafe fn set_values<T: Copy>(
    c: *mut c_void,
    function: &str,
    vr: *const u32,
    n: usize,
    value: *const T,
    make: fn(T) -> Value,
) -> Fmi2Status {
    guarded(c, function, |comp| {
        // SAFETY: the master's arrays of `n` entries.
        let (vr, vals) = unsafe { (slice(vr, n, "vr")?, slice(value, n, "value")?) };
        for (r, v) in vr.iter().zip(vals) {
            comp.instance.set(*r, make(*v))?;
        }
        Ok(())
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetReal(c: *mut c_void, vr: *const u32, n: usize, value: *mut f64) -> Fmi2Status {
    // SAFETY: forwarded as the master gave them.
    unsafe { get_values(c, "fmi2GetReal", vr, n, value, |v| if let Value::Real(x) = v { Some(x) } else { None }) }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetInteger(c: *mut c_void, vr: *const u32, n: usize, value: *mut c_int) -> Fmi2Status {
    // SAFETY: forwarded as the master gave them.
    unsafe { get_values(c, "fmi2GetInteger", vr, n, value, |v| if let Value::Integer(x) = v { Some(x) } else { None }) }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetBoolean(c: *mut c_void, vr: *const u32, n: usize, value: *mut c_int) -> Fmi2Status {
    // SAFETY: forwarded as the master gave them.
    unsafe {
        get_values(c, "fmi2GetBoolean", vr, n, value, |v| {
            if let Value::Boolean(x) = v {
                Some(c_int::from(x))
            } else {
                None
            }
        })
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetString(
    c: *mut c_void,
    _vr: *const u32,
    n: usize,
    _value: *mut *const c_char,
) -> Fmi2Status {
    guarded(
        c,
        "fmi2GetString",
        |_| if n == 0 { Ok(()) } else { Err(FmuError("this FMU has no String variables".into())) },
    )
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetReal(c: *mut c_void, vr: *const u32, n: usize, value: *const f64) -> Fmi2Status {
    // SAFETY: forwarded as the master gave them.
    unsafe { set_values(c, "fmi2SetReal", vr, n, value, Value::Real) }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetInteger(c: *mut c_void, vr: *const u32, n: usize, value: *const c_int) -> Fmi2Status {
    // SAFETY: forwarded as the master gave them.
    unsafe { set_values(c, "fmi2SetInteger", vr, n, value, Value::Integer) }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetBoolean(c: *mut c_void, vr: *const u32, n: usize, value: *const c_int) -> Fmi2Status {
    // SAFETY: forwarded as the master gave them.
    unsafe { set_values(c, "fmi2SetBoolean", vr, n, value, |b| Value::Boolean(b != 0)) }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetString(
    c: *mut c_void,
    _vr: *const u32,
    n: usize,
    _value: *const *const c_char,
) -> Fmi2Status {
    guarded(
        c,
        "fmi2SetString",
        |_| if n == 0 { Ok(()) } else { Err(FmuError("this FMU has no String variables".into())) },
    )
}

/// The answer of a function the model description declares unsupported.
fn unsupported(c: *mut c_void, function: &str, declared: &str) -> Fmi2Status {
    guarded(c, function, |_| Err(FmuError(format!("not supported: the model description declares {declared}"))))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetFMUstate(c: *mut c_void, _state: *mut *mut c_void) -> Fmi2Status {
    unsupported(c, "fmi2GetFMUstate", "canGetAndSetFMUstate=\"false\"")
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetFMUstate(c: *mut c_void, _state: *mut c_void) -> Fmi2Status {
    unsupported(c, "fmi2SetFMUstate", "canGetAndSetFMUstate=\"false\"")
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeFMUstate(c: *mut c_void, _state: *mut *mut c_void) -> Fmi2Status {
    unsupported(c, "fmi2FreeFMUstate", "canGetAndSetFMUstate=\"false\"")
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: *mut c_void,
    _state: *mut c_void,
    _size: *mut usize,
) -> Fmi2Status {
    unsupported(c, "fmi2SerializedFMUstateSize", "canSerializeFMUstate=\"false\"")
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: *mut c_void,
    _state: *mut c_void,
    _bytes: *mut c_char,
    _size: usize,
) -> Fmi2Status {
    unsupported(c, "fmi2SerializeFMUstate", "canSerializeFMUstate=\"false\"")
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: *mut c_void,
    _bytes: *const c_char,
    _size: usize,
    _state: *mut *mut c_void,
) -> Fmi2Status {
    unsupported(c, "fmi2DeSerializeFMUstate", "canSerializeFMUstate=\"false\"")
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: *mut c_void,
    _unknowns: *const u32,
    _n_unknowns: usize,
    _knowns: *const u32,
    _n_knowns: usize,
    _dv_known: *const f64,
    _dv_unknown: *mut f64,
) -> Fmi2Status {
    unsupported(c, "fmi2GetDirectionalDerivative", "providesDirectionalDerivative=\"false\"")
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: *mut c_void,
    _vr: *const u32,
    _n: usize,
    _order: *const c_int,
    _value: *const f64,
) -> Fmi2Status {
    unsupported(c, "fmi2SetRealInputDerivatives", "canInterpolateInputs=\"false\" (inputs are held over a step)")
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: *mut c_void,
    _vr: *const u32,
    _n: usize,
    _order: *const c_int,
    _value: *mut f64,
) -> Fmi2Status {
    unsupported(c, "fmi2GetRealOutputDerivatives", "maxOutputDerivativeOrder=\"0\"")
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2DoStep(c: *mut c_void, t: f64, h: f64, _no_set_state_prior: c_int) -> Fmi2Status {
    guarded(c, "fmi2DoStep", |comp| comp.instance.do_step(t, h))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2CancelStep(c: *mut c_void) -> Fmi2Status {
    unsupported(c, "fmi2CancelStep", "canRunAsynchronuously=\"false\" (a step returns when done)")
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetStatus(c: *mut c_void, _kind: c_int, _value: *mut Fmi2Status) -> Fmi2Status {
    unsupported(c, "fmi2GetStatus", "canRunAsynchronuously=\"false\" (no step is ever pending)")
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetRealStatus(c: *mut c_void, kind: c_int, value: *mut f64) -> Fmi2Status {
    guarded(c, "fmi2GetRealStatus", |comp| {
        if kind != LAST_SUCCESSFUL_TIME {
            return Err(FmuError(format!("status kind {kind} has no Real value (only fmi2LastSuccessfulTime)")));
        }
        // SAFETY: one value, from the master.
        let out = unsafe { slice_mut(value, 1, "value")? };
        out[0] = comp.instance.time_secs();
        Ok(())
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetIntegerStatus(c: *mut c_void, kind: c_int, _value: *mut c_int) -> Fmi2Status {
    guarded(c, "fmi2GetIntegerStatus", |_| Err(FmuError(format!("status kind {kind} has no Integer value"))))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetBooleanStatus(c: *mut c_void, kind: c_int, value: *mut c_int) -> Fmi2Status {
    guarded(c, "fmi2GetBooleanStatus", |comp| {
        if kind != TERMINATED {
            return Err(FmuError(format!("status kind {kind} has no Boolean value (only fmi2Terminated)")));
        }
        // SAFETY: one value, from the master.
        let out = unsafe { slice_mut(value, 1, "value")? };
        out[0] = c_int::from(matches!(comp.instance.phase(), Phase::Terminated));
        Ok(())
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetStringStatus(c: *mut c_void, kind: c_int, _value: *mut *const c_char) -> Fmi2Status {
    guarded(c, "fmi2GetStringStatus", |_| Err(FmuError(format!("status kind {kind} has no String value"))))
}

#[cfg(test)]
mod tests {
    use super::*;

    const SCENARIO: &str = "duration_secs = 1.0\n[model]\nbeam = {}\nelements = 4\n[physics]\nbackend = \"lumped\"\n\
                            [controller]\nkind = \"pid\"\nkp = 1.0\nkd = 0.1\nki = 0.0\n";

    /// An instance made through `fmi2Instantiate` from a scenario in a folder of its own.
    fn instantiate(dir: &std::path::Path, guid: &str, kind: c_int) -> *mut c_void {
        std::fs::write(dir.join(super::super::SCENARIO_RESOURCE), SCENARIO).unwrap();
        let location = CString::new(format!("file://{}", dir.display())).unwrap();
        let guid = CString::new(guid).unwrap();
        // SAFETY: valid strings; no callbacks.
        unsafe { fmi2Instantiate(c"t".as_ptr(), kind, guid.as_ptr(), location.as_ptr(), std::ptr::null(), 0, 0) }
    }

    #[test]
    fn a_panic_inside_a_call_is_fmi2error_and_the_instance_goes_on_after_a_reset() {
        let dir = tempfile::tempdir().unwrap();
        let c = instantiate(dir.path(), &super::super::guid(SCENARIO), CO_SIMULATION);
        assert!(!c.is_null());
        let h = 1.0 / 1200.0;
        // SAFETY: `c` is a live instance throughout.
        unsafe {
            assert_eq!(fmi2EnterInitializationMode(c), OK);
            assert_eq!(fmi2ExitInitializationMode(c), OK);
            assert_eq!(fmi2DoStep(c, 0.0, h, 1), OK);
            assert_eq!(guarded(c, "test", |_| panic!("planted")), ERROR);
            // Failed: no step until a reset.
            assert_eq!(fmi2DoStep(c, h, h, 1), ERROR);
            assert_eq!(fmi2Reset(c), OK);
            assert_eq!(fmi2EnterInitializationMode(c), OK);
            assert_eq!(fmi2ExitInitializationMode(c), OK);
            assert_eq!(fmi2DoStep(c, 0.0, h, 1), OK);
            let mut t = 0.0;
            assert_eq!(fmi2GetRealStatus(c, LAST_SUCCESSFUL_TIME, &mut t), OK);
            assert_eq!(t, h);
            // Null arrays for values asked for: refused, not read.
            assert_eq!(fmi2GetReal(c, std::ptr::null(), 1, std::ptr::null_mut()), ERROR);
            fmi2FreeInstance(c);
            // No instance at all.
            assert_eq!(fmi2DoStep(std::ptr::null_mut(), 0.0, h, 1), ERROR);
        }
    }

    #[test]
    fn instantiation_refuses_another_guid_and_model_exchange() {
        let dir = tempfile::tempdir().unwrap();
        assert!(instantiate(dir.path(), "{00000000-0000-0000-0000-000000000000}", CO_SIMULATION).is_null());
        assert!(instantiate(dir.path(), &super::super::guid(SCENARIO), 0).is_null());
    }

    #[test]
    fn resource_locations_are_file_uris_or_paths() {
        assert_eq!(resource_dir("file:///a%20b/c").unwrap(), std::path::PathBuf::from("/a b/c"));
        assert_eq!(resource_dir("file:/a/c").unwrap(), std::path::PathBuf::from("/a/c"));
        assert_eq!(resource_dir("file://localhost/a").unwrap(), std::path::PathBuf::from("/a"));
        assert_eq!(resource_dir("/plain/path").unwrap(), std::path::PathBuf::from("/plain/path"));
        assert!(resource_dir("file://elsewhere/a").is_err());
        assert!(resource_dir("file:///a%2").is_err());
    }
}
