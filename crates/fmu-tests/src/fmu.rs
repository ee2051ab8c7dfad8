//! Loading a packaged FMU as a master does, for either FMI version ([`Fmi`]): open
//! `<id>.fmu` (a zip archive, FMI 2.0 §2.4, FMI 3.0 §2.5), read its `modelDescription.xml`
//! ([`crate::md`]), extract the version's binary (`binaries/linux64/<id>.so`,
//! `binaries/x86_64-linux/<id>.so`), `dlopen` it with `libloading` and resolve the
//! version's functions by their standard names ([`fmi_runtime::names`]).
//!
//! One library may export the functions of both versions; an [`Fmu<V>`] resolves only
//! those of `V`, so the FMI 2.0 and the FMI 3.0 view of one binary are two loaded FMUs.
//!
//! What is tested is therefore exactly what ships. A missing `.fmu` is a test failure with a
//! message saying how to build it (`scripts/test.sh` packages the FMUs before testing).

use std::any::Any;
use std::collections::HashMap;
use std::ffi::{CStr, c_void};
use std::io::Read;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, OnceLock};

use crate::instance::{Instance, LogBook};
use crate::md::{Element, ModelDescription};

/// An instance pointer of either version (`fmi2Component`, `fmi3Instance`).
pub type Handle = *mut c_void;
/// An FMU-state pointer of either version (`fmi2FMUstate`, `fmi3FMUState`).
pub type State = *mut c_void;

/// The functions that FMI 2.0 and FMI 3.0 declare with the same C signature (statuses as
/// `u32`, serialized bytes as `u8`), taken out of a version's [`Fmi::Api`].
#[derive(Clone, Copy)]
pub struct Common {
    pub free_instance: unsafe extern "C" fn(Handle),
    pub exit_initialization_mode: unsafe extern "C" fn(Handle) -> u32,
    pub terminate: unsafe extern "C" fn(Handle) -> u32,
    pub reset: unsafe extern "C" fn(Handle) -> u32,
    pub get_fmu_state: unsafe extern "C" fn(Handle, *mut State) -> u32,
    pub set_fmu_state: unsafe extern "C" fn(Handle, State) -> u32,
    pub free_fmu_state: unsafe extern "C" fn(Handle, *mut State) -> u32,
    pub serialized_fmu_state_size: unsafe extern "C" fn(Handle, State, *mut usize) -> u32,
    pub serialize_fmu_state: unsafe extern "C" fn(Handle, State, *mut u8, usize) -> u32,
    pub deserialize_fmu_state: unsafe extern "C" fn(Handle, *const u8, usize, *mut State) -> u32,
}

/// The C types of a version's header as this master passes them, grouped by the Rust type
/// they all are: `a, b = T;` declares `pub type a = T;` and `pub type b = T;`.
macro_rules! c_types {
    ($($($name:ident),+ = $ty:ty;)*) => {
        $($(pub type $name = $ty;)+)*
    };
}
pub(crate) use c_types;

/// A C enum's enumerators by value, as `c_enum!` declares them with `names`: the one
/// table its names (for messages) and its number of enumerators come from.
#[derive(Clone, Copy, Debug)]
pub struct CEnum {
    /// The C type (`"fmi2Status"`).
    pub ty: &'static str,
    /// The enumerators, in the order C numbers them from 0.
    pub names: &'static [&'static str],
}

impl CEnum {
    /// The name of `value` (`"fmi2OK"`, or `"fmi2Status(7)"` for no enumerator).
    pub fn name(&self, value: u32) -> String {
        match self.names.get(value as usize) {
            Some(name) => (*name).to_string(),
            None => format!("{}({value})", self.ty),
        }
    }
}

/// A C enum of a version's header as this master passes it: the type as a plain `u32` and
/// one constant per enumerator, numbered from 0 in the order given (as C numbers them), so
/// that a value that is no enumerator stays an ordinary number; with `names f in TABLE`,
/// its [`CEnum`] `TABLE` and the function `f` that names a value for messages (`"fmi2OK"`,
/// or `"fmi2Status(7)"` for no enumerator).
macro_rules! c_enum {
    ($(#[$doc:meta])* $ty:ident { $($name:ident),+ $(,)? } names $names:ident in $table:ident) => {
        $crate::fmu::c_enum!($(#[$doc])* $ty { $($name),+ });
        #[doc = concat!("The enumerators of `", stringify!($ty), "`.")]
        pub const $table: $crate::fmu::CEnum =
            $crate::fmu::CEnum { ty: stringify!($ty), names: &[$(stringify!($name)),+] };
        #[doc = concat!("The name of a `", stringify!($ty), "`, for messages.")]
        pub fn $names(value: $ty) -> String {
            $table.name(value)
        }
    };
    ($(#[$doc:meta])* $ty:ident { $($name:ident),+ $(,)? }) => {
        $(#[$doc])*
        pub type $ty = u32;
        $crate::fmu::c_enum!(@numbered $ty, 0; $($name)+);
    };
    (@numbered $ty:ident, $n:expr; $first:ident $($rest:ident)*) => {
        pub const $first: $ty = $n;
        $crate::fmu::c_enum!(@numbered $ty, $n + 1; $($rest)*);
    };
    (@numbered $ty:ident, $n:expr;) => {};
}
pub(crate) use c_enum;

/// What an FMI version contributes to the generic loader, modelDescription reader and
/// instance: its function table, where its archives and binaries are, and how its
/// modelDescription spells identity and variables. Implemented by [`crate::fmi2::Fmi2`] and
/// [`crate::fmi3::Fmi3`].
pub trait Fmi: Copy + std::fmt::Debug + Default + Send + Sync + 'static {
    /// `"FMI 2.0"`, `"FMI 3.0"`: for messages.
    const NAME: &'static str;
    /// The folder of this version's archives inside [`crate::fmu_dir`] (`""`: the folder
    /// itself).
    const FOLDER: &'static str;
    /// The archive folder of the x86-64 Linux binary.
    const BINARIES: &'static str;
    /// The attribute of `<fmiModelDescription>` that holds the token instantiation checks.
    const TOKEN: &'static str;
    /// The version's functions, resolved by name.
    type Api: FunctionTable;
    /// The variable types of the modelDescription.
    type Type: Copy + std::fmt::Debug + PartialEq + Eq + std::hash::Hash + Send + Sync + 'static;

    /// The field of [`Fmi::Api`] that instantiates for Co-Simulation.
    const INSTANTIATE: &'static str;
    /// The field of [`Fmi::Api`] that deserializes an FMU state.
    const DESERIALIZE: &'static str = <Self::Api as FunctionTable>::DESERIALIZE;
    /// `fmi2OK`/`fmi3OK`, `fmi2Warning`/`fmi3Warning` and `fmi2Error`/`fmi3Error`: both
    /// versions' status enums begin OK, Warning, Discard, Error, Fatal (as `u32`).
    const OK: u32 = 0;
    const WARNING: u32 = 1;
    const ERROR: u32 = 3;

    /// The C symbol of the field `field` of [`Fmi::Api`] (e.g. `"get_fmu_state"`).
    fn symbol(field: &str) -> &'static str {
        Self::Api::symbol(field)
    }
    /// The functions both versions declare alike.
    fn common(api: &Self::Api) -> Common {
        api.common()
    }
    /// The version's status enum (fmi2Status, fmi3Status).
    const STATUS: CEnum;
    /// A status's name (`"fmi2OK"` …), for messages.
    fn status_name(status: u32) -> String {
        Self::STATUS.name(status)
    }
    /// The version's Co-Simulation instantiation as a well-behaved master: the token of the
    /// packaged modelDescription, no resource location, no optional features; its logger
    /// records into `book`, which the caller keeps alive as long as the instance. NULL if
    /// the FMU refuses.
    fn instantiate(fmu: &Fmu<Self>, name: &CStr, logging_on: bool, book: &LogBook) -> Handle;
    /// Initialization as a well-behaved master at `start` (no tolerance, no stop time),
    /// with `configure` run in initialization mode (where parameters and inputs may be
    /// set), asserting that every call succeeds.
    fn initialize_with(
        inst: &Instance<Self>,
        start: f64,
        configure: &mut dyn FnMut(&Instance<Self>),
    );
    /// One communication step from `t` by `h`, asserting OK (or Warning).
    fn step_ok(inst: &Instance<Self>, t: f64, h: f64);
    /// Every number the instance shows (its Real/Float64, Integer/Int32 and Boolean
    /// values, in table order) as bits, asserting that they are readable.
    fn bits(inst: &Instance<Self>) -> Vec<u64>;
    /// The value references of the `n` elements of the variable `name` (FMI 2.0: the scalars
    /// `name[1]` … `name[n]`, or `name` itself for `n` = 1; FMI 3.0: the one array).
    fn element_vrs(md: &ModelDescription<Self>, name: &str, n: usize) -> Vec<u32>;
    /// The start value of element `e` (0-based) of the array variable `name`, as a number.
    fn element_start(md: &ModelDescription<Self>, name: &str, e: usize) -> Option<f64>;
    /// Sets the Real (Float64) values of `vrs` (as [`Fmi::element_vrs`] gives them).
    fn set_reals(inst: &Instance<Self>, vrs: &[u32], values: &[f64]) -> u32;
    /// Sets the Integer (Int32) scalar `name` to `value`, asserting that the call succeeded.
    fn set_integer_ok(inst: &Instance<Self>, name: &str, value: i32);
    /// What the element `name` of `<ModelVariables>` is.
    fn element(name: &str) -> Element<Self::Type>;
    /// The variability of a variable of type `ty` that does not write one.
    fn default_variability(ty: Self::Type) -> &'static str;
    /// A `start` attribute as the start values of the variable's elements.
    fn start_values(start: &str) -> Vec<String>;

    /// The path of `<model_identifier>.fmu` of this version (it may not exist yet).
    fn path(model_identifier: &str) -> PathBuf {
        crate::fmu_dir().join(Self::FOLDER).join(format!("{model_identifier}.fmu"))
    }
}

/// A version's table of functions ([`Fmi::Api`]), made by `api_struct!`.
pub trait FunctionTable: Sized + Copy + Send + Sync + 'static {
    /// The C symbols of the table, in its order (equal to the one list of names, which a
    /// unit test checks).
    const SYMBOLS: &[&str];
    /// The fields of the table, in its order.
    const FIELDS: &[&str];
    /// The field that deserializes an FMU state (FMI 2.0 spells it `de_serialize_fmu_state`).
    const DESERIALIZE: &'static str;

    /// Every function from `library` (`file` names it in errors), looked up by the names
    /// of the one list.
    fn resolve(library: &libloading::Library, file: &str) -> Result<Self, LoadError>;
    /// The functions both versions declare alike.
    fn common(&self) -> Common;

    /// The C symbol of the field `field`, for messages.
    ///
    /// # Panics
    /// If the table has no such field.
    fn symbol(field: &str) -> &'static str {
        let k = Self::FIELDS.iter().position(|f| *f == field).expect("a field of the table");
        Self::SYMBOLS[k]
    }
}

/// The struct of one version's functions, its `resolve` and its [`Common`] (`$deserialize`:
/// the version's field for `DeserializeFMUstate`, which FMI 2.0 spells
/// `de_serialize_fmu_state`), from the version's table (`fmi2_functions!`,
/// `fmi3_functions!`).
#[doc(hidden)]
#[macro_export]
macro_rules! api_struct {
    (
        $(#[$doc:meta])* Api = $names:path, common with $deserialize:ident;
        $($field:ident: $symbol:ident => $ty:ty;)*
    ) => {
        $(#[$doc])*
        #[allow(clippy::type_complexity)]
        #[derive(Clone, Copy)]
        pub struct Api {
            $(pub $field: $ty,)*
        }

        impl $crate::fmu::FunctionTable for Api {
            const SYMBOLS: &[&str] = &[$(stringify!($symbol)),*];
            const FIELDS: &[&str] = &[$(stringify!($field)),*];
            const DESERIALIZE: &'static str = stringify!($deserialize);

            fn resolve(
                library: &libloading::Library,
                file: &str,
            ) -> Result<Api, $crate::fmu::LoadError> {
                let mut names = $names.iter().copied();
                let mut next = || names.next().expect("the table and the list have one length");
                Ok(Api { $($field: $crate::fmu::symbol(library, next(), file)?,)* })
            }

            fn common(&self) -> $crate::fmu::Common {
                $crate::fmu::Common {
                    free_instance: self.free_instance,
                    exit_initialization_mode: self.exit_initialization_mode,
                    terminate: self.terminate,
                    reset: self.reset,
                    get_fmu_state: self.get_fmu_state,
                    set_fmu_state: self.set_fmu_state,
                    free_fmu_state: self.free_fmu_state,
                    serialized_fmu_state_size: self.serialized_fmu_state_size,
                    serialize_fmu_state: self.serialize_fmu_state,
                    deserialize_fmu_state: self.$deserialize,
                }
            }
        }
    };
}

/// The [`Fmi::Api`] of version `$version` (`fmi2` or `fmi3`) of an FMU crate linked into
/// this process with its exports, e.g. `fmu_tests::linked_api!(fmi3, fmu_plant)`: for the
/// libFuzzer targets, which instrument the FMU's code. Only one FMU crate can be linked per
/// binary: the symbols have the standard names.
///
/// The exports may declare `fmi3Boolean` as Rust `bool` where the table has `u8`: the same
/// ABI (one byte, passed and returned like an unsigned char), so each function pointer is
/// cast to the type of its field.
#[macro_export]
macro_rules! linked_api {
    (fmi2, $krate:ident) => {
        $crate::fmi2_functions!(linked_struct $crate::fmi2::Api, $krate)
    };
    (fmi3, $krate:ident) => {
        $crate::fmi3_functions!(linked_struct $crate::fmi3::Api, $krate)
    };
}

#[doc(hidden)]
#[macro_export]
macro_rules! linked_struct {
    ($api:path, $krate:ident; $($field:ident: $symbol:ident => $ty:ty;)*) => {{
        type Api = $api;
        Api {
            $(
                // SAFETY: the function the linked crate exports under the standard name,
                // cast to the header's type of that symbol (identical ABI, see above).
                $field: unsafe {
                    ::std::mem::transmute::<*const (), _>($krate::$symbol as *const ())
                },
            )*
        }
    }};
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

/// The function `name` of `library`, copied out as a `T`. Only for the `resolve` of the
/// [`Fmi::Api`] tables.
#[doc(hidden)]
pub fn symbol<T: Copy>(
    library: &libloading::Library,
    name: &'static str,
    file: &str,
) -> Result<T, LoadError> {
    let mut c_name = name.as_bytes().to_vec();
    c_name.push(0);
    // SAFETY: every `T` requested by a `resolve` is the function-pointer type that the FMI
    // headers (fmi2FunctionTypes.h, fmi3FunctionTypes.h, with `bool` as `u8`: the same ABI)
    // give the symbol `name`; the copied pointer is used only while the library stays
    // loaded, which is forever (see `Fmu`).
    unsafe { library.get::<T>(&c_name) }.map(|s| *s).map_err(|source| LoadError::Symbol {
        library: file.to_string(),
        symbol: name,
        source,
    })
}

/// A loaded FMU of version `V`: its model description and its functions. The library stays
/// loaded for the life of the process (the value is leaked by [`load`]).
pub struct Fmu<V: Fmi> {
    pub md: ModelDescription<V>,
    pub api: V::Api,
    /// Where the archive was read from.
    pub archive: PathBuf,
    /// The loaded library; `None` for a model linked into the process ([`Fmu::linked`]).
    _library: Option<libloading::Library>,
}

impl<V: Fmi> Fmu<V> {
    /// Opens `archive`, extracts its binary into a private temporary folder, loads it and
    /// removes the extracted file again (the mapping stays valid on Linux).
    pub fn open(archive: &Path) -> Result<Fmu<V>, LoadError> {
        let mut zip = Archive::open(archive)?;
        let md = ModelDescription::<V>::parse(&zip.model_description()?)?;
        let entry = format!("{}/{}.so", V::BINARIES, md.model_identifier);
        let library = zip.load_library(&entry, &md.model_identifier)?;
        let api = V::Api::resolve(&library, &entry)?;
        Ok(Fmu { md, api, archive: archive.to_path_buf(), _library: Some(library) })
    }

    /// The FMU of `archive` with the functions of a model linked into this process (see
    /// [`linked_api!`]) instead of its shared library: the modelDescription is the packaged
    /// one, the code is compiled with the caller's flags (e.g. the coverage instrumentation
    /// of libFuzzer, and AddressSanitizer), and it is called through the same C ABI.
    pub fn linked(archive: &Path, api: V::Api) -> Result<Fmu<V>, LoadError> {
        let md = ModelDescription::<V>::parse(&Archive::open(archive)?.model_description()?)?;
        Ok(Fmu { md, api, archive: archive.to_path_buf(), _library: None })
    }

    pub fn id(&self) -> &str {
        &self.md.model_identifier
    }
}

/// The FMU `<model_identifier>` of version `V` ([`Fmi::path`]), loaded once per process.
///
/// # Panics
/// If the archive is missing or broken, with a message saying how to build it: a test
/// that needs an FMU fails rather than skips.
#[track_caller]
pub fn load<V: Fmi>(model_identifier: &str) -> &'static Fmu<V> {
    // One cache for every version (a static is not per instantiation of a generic function).
    type Cache = HashMap<(&'static str, String), &'static (dyn Any + Send + Sync)>;
    static LOADED: OnceLock<Mutex<Cache>> = OnceLock::new();
    let cache = LOADED.get_or_init(|| Mutex::new(HashMap::new()));
    let mut cache = cache.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
    let key = (V::NAME, model_identifier.to_string());
    if let Some(fmu) = cache.get(&key) {
        return fmu.downcast_ref().expect("cached under its version");
    }
    let path = V::path(model_identifier);
    let fmu: &'static Fmu<V> = match Fmu::open(&path) {
        Ok(fmu) => Box::leak(Box::new(fmu)),
        Err(e) => panic!("cannot load the {} FMU {model_identifier:?}: {e}", V::NAME),
    };
    assert_eq!(
        fmu.md.model_identifier,
        model_identifier,
        "{}: the archive holds another model",
        path.display()
    );
    cache.insert(key, fmu);
    fmu
}

#[cfg(test)]
mod tests {
    use fmi_runtime::names::{FMI2_FUNCTIONS, FMI3_FUNCTIONS};

    use super::FunctionTable;

    #[test]
    fn the_function_tables_are_the_one_list_of_names_in_its_order() {
        assert_eq!(crate::fmi2::Api::SYMBOLS, FMI2_FUNCTIONS);
        assert_eq!(crate::fmi3::Api::SYMBOLS, FMI3_FUNCTIONS);
    }
}
