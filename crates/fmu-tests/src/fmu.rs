//! Loading a packaged FMU as a master does: open `<id>.fmu` (a zip archive, FMI 2.0 §2.4),
//! read its `modelDescription.xml`, extract `binaries/linux64/<id>.so`, `dlopen` it with
//! `libloading` and resolve the 34 fmi2 functions by their standard names.
//!
//! What is tested is therefore exactly what ships. A missing `.fmu` is a test failure with a
//! message saying how to build it (`scripts/test.sh` packages the FMUs before testing).

use std::collections::HashMap;
use std::ffi::c_char;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, OnceLock};

use fmi_runtime::fmi2::ffi::*;

use crate::md::ModelDescription;

/// The fmi2 functions of one loaded library (FMI 2.0 `fmi2FunctionTypes.h`).
#[allow(clippy::type_complexity)]
#[derive(Clone, Copy)]
pub struct Api {
    pub get_types_platform: unsafe extern "C" fn() -> *const c_char,
    pub get_version: unsafe extern "C" fn() -> *const c_char,
    pub set_debug_logging:
        unsafe extern "C" fn(fmi2Component, fmi2Boolean, usize, *const fmi2String) -> fmi2Status,
    pub instantiate: unsafe extern "C" fn(
        fmi2String,
        fmi2Type,
        fmi2String,
        fmi2String,
        *const fmi2CallbackFunctions,
        fmi2Boolean,
        fmi2Boolean,
    ) -> fmi2Component,
    pub free_instance: unsafe extern "C" fn(fmi2Component),
    pub setup_experiment: unsafe extern "C" fn(
        fmi2Component,
        fmi2Boolean,
        fmi2Real,
        fmi2Real,
        fmi2Boolean,
        fmi2Real,
    ) -> fmi2Status,
    pub enter_initialization_mode: unsafe extern "C" fn(fmi2Component) -> fmi2Status,
    pub exit_initialization_mode: unsafe extern "C" fn(fmi2Component) -> fmi2Status,
    pub terminate: unsafe extern "C" fn(fmi2Component) -> fmi2Status,
    pub reset: unsafe extern "C" fn(fmi2Component) -> fmi2Status,
    pub get_real: unsafe extern "C" fn(
        fmi2Component,
        *const fmi2ValueReference,
        usize,
        *mut fmi2Real,
    ) -> fmi2Status,
    pub get_integer: unsafe extern "C" fn(
        fmi2Component,
        *const fmi2ValueReference,
        usize,
        *mut fmi2Integer,
    ) -> fmi2Status,
    pub get_boolean: unsafe extern "C" fn(
        fmi2Component,
        *const fmi2ValueReference,
        usize,
        *mut fmi2Boolean,
    ) -> fmi2Status,
    pub get_string: unsafe extern "C" fn(
        fmi2Component,
        *const fmi2ValueReference,
        usize,
        *mut fmi2String,
    ) -> fmi2Status,
    pub set_real: unsafe extern "C" fn(
        fmi2Component,
        *const fmi2ValueReference,
        usize,
        *const fmi2Real,
    ) -> fmi2Status,
    pub set_integer: unsafe extern "C" fn(
        fmi2Component,
        *const fmi2ValueReference,
        usize,
        *const fmi2Integer,
    ) -> fmi2Status,
    pub set_boolean: unsafe extern "C" fn(
        fmi2Component,
        *const fmi2ValueReference,
        usize,
        *const fmi2Boolean,
    ) -> fmi2Status,
    pub set_string: unsafe extern "C" fn(
        fmi2Component,
        *const fmi2ValueReference,
        usize,
        *const fmi2String,
    ) -> fmi2Status,
    pub get_fmu_state: unsafe extern "C" fn(fmi2Component, *mut fmi2FMUstate) -> fmi2Status,
    pub set_fmu_state: unsafe extern "C" fn(fmi2Component, fmi2FMUstate) -> fmi2Status,
    pub free_fmu_state: unsafe extern "C" fn(fmi2Component, *mut fmi2FMUstate) -> fmi2Status,
    pub serialized_fmu_state_size:
        unsafe extern "C" fn(fmi2Component, fmi2FMUstate, *mut usize) -> fmi2Status,
    pub serialize_fmu_state:
        unsafe extern "C" fn(fmi2Component, fmi2FMUstate, *mut fmi2Byte, usize) -> fmi2Status,
    pub de_serialize_fmu_state: unsafe extern "C" fn(
        fmi2Component,
        *const fmi2Byte,
        usize,
        *mut fmi2FMUstate,
    ) -> fmi2Status,
    pub get_directional_derivative: unsafe extern "C" fn(
        fmi2Component,
        *const fmi2ValueReference,
        usize,
        *const fmi2ValueReference,
        usize,
        *const fmi2Real,
        *mut fmi2Real,
    ) -> fmi2Status,
    pub set_real_input_derivatives: unsafe extern "C" fn(
        fmi2Component,
        *const fmi2ValueReference,
        usize,
        *const fmi2Integer,
        *const fmi2Real,
    ) -> fmi2Status,
    pub get_real_output_derivatives: unsafe extern "C" fn(
        fmi2Component,
        *const fmi2ValueReference,
        usize,
        *const fmi2Integer,
        *mut fmi2Real,
    ) -> fmi2Status,
    pub do_step: unsafe extern "C" fn(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean) -> fmi2Status,
    pub cancel_step: unsafe extern "C" fn(fmi2Component) -> fmi2Status,
    pub get_status:
        unsafe extern "C" fn(fmi2Component, fmi2StatusKind, *mut fmi2Status) -> fmi2Status,
    pub get_real_status:
        unsafe extern "C" fn(fmi2Component, fmi2StatusKind, *mut fmi2Real) -> fmi2Status,
    pub get_integer_status:
        unsafe extern "C" fn(fmi2Component, fmi2StatusKind, *mut fmi2Integer) -> fmi2Status,
    pub get_boolean_status:
        unsafe extern "C" fn(fmi2Component, fmi2StatusKind, *mut fmi2Boolean) -> fmi2Status,
    pub get_string_status:
        unsafe extern "C" fn(fmi2Component, fmi2StatusKind, *mut fmi2String) -> fmi2Status,
}

/// Why an FMU could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    #[error(
        "{path} is missing: build and package the FMUs first with \
         `cargo run -p fmu-pack --release -- --out {dir}` (scripts/test.sh does this before the tests; \
         ${env} selects another folder)",
        path = .0.display(), dir = .0.parent().map(|p| p.display().to_string()).unwrap_or_default(), env = crate::FMU_DIR_ENV
    )]
    Missing(PathBuf),
    #[error("{path}: {what}", path = .path.display())]
    Archive { path: PathBuf, what: String },
    #[error("{path}: {source}", path = .path.display())]
    Io { path: PathBuf, source: std::io::Error },
    #[error("{0}")]
    Description(#[from] crate::md::MdError),
    #[error("{path}: cannot load the shared library: {source}", path = .path.display())]
    Dlopen { path: PathBuf, source: libloading::Error },
    #[error("{library}: the function {symbol} is not exported: {source}")]
    Symbol { library: String, symbol: &'static str, source: libloading::Error },
}

/// A loaded FMU: its model description and its functions. The library stays loaded for
/// the life of the process (the value is leaked by [`load`]).
pub struct Fmu {
    pub md: ModelDescription,
    pub api: Api,
    /// Where the archive was read from.
    pub archive: PathBuf,
    /// The loaded library; `None` for a model linked into the process ([`Fmu::linked`]).
    _library: Option<libloading::Library>,
}

/// An opened `.fmu` archive, of either FMI version: its modelDescription.xml and the shared
/// library of one of its binaries.
pub(crate) struct Archive {
    path: PathBuf,
    zip: zip::ZipArchive<std::fs::File>,
}

impl Archive {
    pub(crate) fn open(path: &Path) -> Result<Archive, LoadError> {
        if !path.is_file() {
            return Err(LoadError::Missing(path.to_path_buf()));
        }
        let file = std::fs::File::open(path)
            .map_err(|source| LoadError::Io { path: path.into(), source })?;
        let zip = zip::ZipArchive::new(file).map_err(|e| archive_error(path, e))?;
        Ok(Archive { path: path.to_path_buf(), zip })
    }

    fn entry(&mut self, name: &str) -> Result<Vec<u8>, LoadError> {
        let path = &self.path;
        let mut entry = self
            .zip
            .by_name(name)
            .map_err(|e| archive_error(path, format!("no entry {name}: {e}")))?;
        let mut bytes = Vec::new();
        entry
            .read_to_end(&mut bytes)
            .map_err(|e| archive_error(path, format!("reading {name}: {e}")))?;
        Ok(bytes)
    }

    /// The text of modelDescription.xml.
    pub(crate) fn model_description(&mut self) -> Result<String, LoadError> {
        let xml = self.entry("modelDescription.xml")?;
        String::from_utf8(xml)
            .map_err(|e| archive_error(&self.path, format!("modelDescription.xml: {e}")))
    }

    /// Extracts the binary `entry` (e.g. `binaries/linux64/<id>.so`) into a private
    /// temporary folder, loads it and removes the extracted file again (the mapping stays
    /// valid on Linux).
    pub(crate) fn load_library(
        &mut self,
        entry: &str,
        model_identifier: &str,
    ) -> Result<libloading::Library, LoadError> {
        let binary = self.entry(entry)?;
        let dir = std::env::temp_dir().join(format!(
            "fmu-tests-{}-{}-{}",
            std::process::id(),
            model_identifier,
            std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_nanos())
        ));
        let io = |path: &Path| {
            let path = path.to_path_buf();
            move |source| LoadError::Io { path, source }
        };
        std::fs::create_dir_all(&dir).map_err(io(&dir))?;
        let so = dir.join(format!("{model_identifier}.so"));
        std::fs::write(&so, &binary).map_err(io(&so))?;
        // SAFETY: loading runs the library's initializers; the FMU is a Rust cdylib of this
        // workspace whose only initializers are those of the Rust runtime.
        let library = unsafe { libloading::Library::new(&so) };
        // The mapping keeps the code alive; the file is no longer needed.
        let _ = std::fs::remove_file(&so);
        let _ = std::fs::remove_dir(&dir);
        library.map_err(|source| LoadError::Dlopen { path: so.clone(), source })
    }
}

fn archive_error(path: &Path, what: impl std::fmt::Display) -> LoadError {
    LoadError::Archive { path: path.to_path_buf(), what: what.to_string() }
}

/// The function `name` of `library`, copied out as a `T`. Only for the `resolve` functions
/// of this module and of [`crate::fmu3`].
pub(crate) fn symbol<T: Copy>(
    library: &libloading::Library,
    name: &'static str,
    file: &str,
) -> Result<T, LoadError> {
    let mut c_name = name.as_bytes().to_vec();
    c_name.push(0);
    // SAFETY: every `T` requested by a `resolve` is the function-pointer type that the FMI
    // headers (fmi2FunctionTypes.h, fmi3FunctionTypes.h, with `bool` as `u8`: the same ABI)
    // give the symbol `name`; the copied pointer is used only while the library stays
    // loaded, which is forever (see `Fmu`, `Fmu3`).
    unsafe { library.get::<T>(&c_name) }.map(|s| *s).map_err(|source| LoadError::Symbol {
        library: file.to_string(),
        symbol: name,
        source,
    })
}

fn resolve(library: &libloading::Library, file: &str) -> Result<Api, LoadError> {
    Ok(Api {
        get_types_platform: symbol(library, "fmi2GetTypesPlatform", file)?,
        get_version: symbol(library, "fmi2GetVersion", file)?,
        set_debug_logging: symbol(library, "fmi2SetDebugLogging", file)?,
        instantiate: symbol(library, "fmi2Instantiate", file)?,
        free_instance: symbol(library, "fmi2FreeInstance", file)?,
        setup_experiment: symbol(library, "fmi2SetupExperiment", file)?,
        enter_initialization_mode: symbol(library, "fmi2EnterInitializationMode", file)?,
        exit_initialization_mode: symbol(library, "fmi2ExitInitializationMode", file)?,
        terminate: symbol(library, "fmi2Terminate", file)?,
        reset: symbol(library, "fmi2Reset", file)?,
        get_real: symbol(library, "fmi2GetReal", file)?,
        get_integer: symbol(library, "fmi2GetInteger", file)?,
        get_boolean: symbol(library, "fmi2GetBoolean", file)?,
        get_string: symbol(library, "fmi2GetString", file)?,
        set_real: symbol(library, "fmi2SetReal", file)?,
        set_integer: symbol(library, "fmi2SetInteger", file)?,
        set_boolean: symbol(library, "fmi2SetBoolean", file)?,
        set_string: symbol(library, "fmi2SetString", file)?,
        get_fmu_state: symbol(library, "fmi2GetFMUstate", file)?,
        set_fmu_state: symbol(library, "fmi2SetFMUstate", file)?,
        free_fmu_state: symbol(library, "fmi2FreeFMUstate", file)?,
        serialized_fmu_state_size: symbol(library, "fmi2SerializedFMUstateSize", file)?,
        serialize_fmu_state: symbol(library, "fmi2SerializeFMUstate", file)?,
        de_serialize_fmu_state: symbol(library, "fmi2DeSerializeFMUstate", file)?,
        get_directional_derivative: symbol(library, "fmi2GetDirectionalDerivative", file)?,
        set_real_input_derivatives: symbol(library, "fmi2SetRealInputDerivatives", file)?,
        get_real_output_derivatives: symbol(library, "fmi2GetRealOutputDerivatives", file)?,
        do_step: symbol(library, "fmi2DoStep", file)?,
        cancel_step: symbol(library, "fmi2CancelStep", file)?,
        get_status: symbol(library, "fmi2GetStatus", file)?,
        get_real_status: symbol(library, "fmi2GetRealStatus", file)?,
        get_integer_status: symbol(library, "fmi2GetIntegerStatus", file)?,
        get_boolean_status: symbol(library, "fmi2GetBooleanStatus", file)?,
        get_string_status: symbol(library, "fmi2GetStringStatus", file)?,
    })
}

impl Fmu {
    /// Opens `archive`, extracts its binary into a private temporary folder, loads it and
    /// removes the extracted file again (the mapping stays valid on Linux).
    pub fn open(archive: &Path) -> Result<Fmu, LoadError> {
        let mut zip = Archive::open(archive)?;
        let md = ModelDescription::parse(&zip.model_description()?)?;
        let entry = format!("binaries/linux64/{}.so", md.model_identifier);
        let library = zip.load_library(&entry, &md.model_identifier)?;
        let api = resolve(&library, &entry)?;
        Ok(Fmu { md, api, archive: archive.to_path_buf(), _library: Some(library) })
    }

    /// The FMU of `archive` with the functions of a model linked into this process
    /// (the FMU crate with its feature `export`, see [`linked_api!`]) instead of its
    /// shared library: the modelDescription is the packaged one, the code is compiled
    /// with the caller's flags (e.g. the coverage instrumentation of libFuzzer, and
    /// AddressSanitizer), and it is called through the same C ABI.
    pub fn linked(archive: &Path, api: Api) -> Result<Fmu, LoadError> {
        let md = ModelDescription::parse(&Archive::open(archive)?.model_description()?)?;
        Ok(Fmu { md, api, archive: archive.to_path_buf(), _library: None })
    }

    pub fn id(&self) -> &str {
        &self.md.model_identifier
    }
}

/// The FMU `<model_identifier>.fmu` of [`crate::fmu_dir`], loaded once per process.
///
/// # Panics
/// If the archive is missing or broken, with a message saying how to build it: a test
/// that needs an FMU fails rather than skips.
#[track_caller]
pub fn load(model_identifier: &str) -> &'static Fmu {
    static LOADED: OnceLock<Mutex<HashMap<String, &'static Fmu>>> = OnceLock::new();
    let cache = LOADED.get_or_init(|| Mutex::new(HashMap::new()));
    let mut cache = cache.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
    if let Some(fmu) = cache.get(model_identifier) {
        return fmu;
    }
    let path = crate::fmu_path(model_identifier);
    let fmu = match Fmu::open(&path) {
        Ok(fmu) => &*Box::leak(Box::new(fmu)),
        Err(e) => panic!("cannot load the FMU {model_identifier:?}: {e}"),
    };
    assert_eq!(
        fmu.md.model_identifier,
        model_identifier,
        "{}: the archive holds another model",
        path.display()
    );
    cache.insert(model_identifier.to_string(), fmu);
    fmu
}

/// The [`Api`] of an FMU crate linked into this process with its feature `export` (whose
/// `fmi_runtime::export_fmi2!` defines the fmi2 functions at the crate root), e.g.
/// `fmu_tests::linked_api!(fmu_plant)`. Only one FMU crate can be linked this way per
/// binary: the symbols have the standard names.
#[macro_export]
macro_rules! linked_api {
    ($krate:ident) => {
        $crate::fmu::Api {
            get_types_platform: $krate::fmi2GetTypesPlatform,
            get_version: $krate::fmi2GetVersion,
            set_debug_logging: $krate::fmi2SetDebugLogging,
            instantiate: $krate::fmi2Instantiate,
            free_instance: $krate::fmi2FreeInstance,
            setup_experiment: $krate::fmi2SetupExperiment,
            enter_initialization_mode: $krate::fmi2EnterInitializationMode,
            exit_initialization_mode: $krate::fmi2ExitInitializationMode,
            terminate: $krate::fmi2Terminate,
            reset: $krate::fmi2Reset,
            get_real: $krate::fmi2GetReal,
            get_integer: $krate::fmi2GetInteger,
            get_boolean: $krate::fmi2GetBoolean,
            get_string: $krate::fmi2GetString,
            set_real: $krate::fmi2SetReal,
            set_integer: $krate::fmi2SetInteger,
            set_boolean: $krate::fmi2SetBoolean,
            set_string: $krate::fmi2SetString,
            get_fmu_state: $krate::fmi2GetFMUstate,
            set_fmu_state: $krate::fmi2SetFMUstate,
            free_fmu_state: $krate::fmi2FreeFMUstate,
            serialized_fmu_state_size: $krate::fmi2SerializedFMUstateSize,
            serialize_fmu_state: $krate::fmi2SerializeFMUstate,
            de_serialize_fmu_state: $krate::fmi2DeSerializeFMUstate,
            get_directional_derivative: $krate::fmi2GetDirectionalDerivative,
            set_real_input_derivatives: $krate::fmi2SetRealInputDerivatives,
            get_real_output_derivatives: $krate::fmi2GetRealOutputDerivatives,
            do_step: $krate::fmi2DoStep,
            cancel_step: $krate::fmi2CancelStep,
            get_status: $krate::fmi2GetStatus,
            get_real_status: $krate::fmi2GetRealStatus,
            get_integer_status: $krate::fmi2GetIntegerStatus,
            get_boolean_status: $krate::fmi2GetBooleanStatus,
            get_string_status: $krate::fmi2GetStringStatus,
        }
    };
}
