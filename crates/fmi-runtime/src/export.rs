//! The machinery of the export macros [`export_fmi2!`](crate::export_fmi2) and
//! [`export_fmi3!`](crate::export_fmi3), written once for both versions.
//!
//! A version's export macro is a table: one entry per exported C function, in the order of
//! [`names`](crate::names), each naming its family, the C signature and what the family
//! needs. [`__export_functions!`](crate::__export_functions) turns every entry into one
//! `#[unsafe(no_mangle)] pub unsafe extern "C" fn` through the family's arm of
//! [`__export_function!`](crate::__export_function), and emits the names of the functions it
//! defined as a hidden constant (`FMI2_EXPORTED_FUNCTIONS`, `FMI3_EXPORTED_FUNCTIONS`), so
//! that a test can compare them with [`names`](crate::names): the list is made by the same
//! expansion that defines the functions, and cannot drift from them.
//!
//! The families (`$v` is the version module, `fmi2` or `fmi3`):
//!
//! - `plain { f }`: `$v::abi::f()`, no instance and no model (the version strings);
//! - `forward { f }`: `$v::abi::f::<Model>(the arguments unchanged)`;
//! - `shared { f }`, without a signature: `shim::f::<Model, Marker>(the arguments)`, a
//!   function whose shim both versions share ([`crate::shim`]; `Marker` is the version's
//!   [`Version`](crate::version::Version), named in the table's header). Its C signature
//!   is written once, in [`__export_shared!`](crate::__export_shared), in the version's
//!   types (`Status<V>`, `Flag<V>`: the same C types as the header's);
//! - `values { get|set method call; vr nvr values n }`: a getter or setter,
//!   `shim::get`/`shim::set` over the two arrays (`n`: the number of values, FMI 2.0's
//!   `nvr`) with the shared instance's `method` and the version's `call`;
//! - `unsupported { why }`: refused with the version's Error status and `"<name>: why"`;
//! - `absent { direction "Type" vr nvr n }`: a getter or setter of a type the FMU has no
//!   variables of (`$v::abi::no_variables_of_type`);
//! - `refused_instantiate { visible loggingOn environment logger }`: the instantiation of an
//!   interface type the FMU does not provide (`$v::abi::instantiate_other`).
//!
//! A new interface type (Model Exchange) adds its functions as entries of the same families
//! (or one new family here), in both versions' tables.

/// Exports the FMI 2.0 and the FMI 3.0 Co-Simulation C API of a model from one library
/// (the `fmi2*` and `fmi3*` names do not clash): [`export_fmi2!`](crate::export_fmi2) and
/// [`export_fmi3!`](crate::export_fmi3) with the value-reference index implemented once.
/// Invoke it once, at the crate root of the FMU's `cdylib`, as
/// `fmi_runtime::export_fmi!(MyModel);`.
#[macro_export]
macro_rules! export_fmi {
    ($model:ty) => {
        $crate::__export_index!($model);
        $crate::__export_fmi2_functions!($model);
        $crate::__export_fmi3_functions!($model);
    };
}

/// The value-reference index of the model's variable table, computed at compile time (see
/// [`index`](crate::index)): what every version's export needs once.
#[doc(hidden)]
#[macro_export]
macro_rules! __export_index {
    ($model:ty) => {
        impl $crate::index::Indexed for $model {
            const VR_INDEX: &'static $crate::index::VrIndex =
                &$crate::vr_index!(<$model as $crate::Model>::INTERFACE);
        }
    };
}

/// Defines the exported functions of one version's table; see the [module](self).
#[doc(hidden)]
#[macro_export]
macro_rules! __export_functions {
    (
        version: $v:ident,
        marker: $marker:ident,
        contract: $contract:literal,
        model: $model:ty,
        list: $list:ident;
        $(
            $family:ident $name:ident $(($($arg:ident: $ty:ty),* $(,)?) $(-> $ret:ty)?)? {
                $($how:tt)*
            }
        )*
    ) => {
        $(
            $crate::__export_function! {
                $family, $v, $marker, $contract, $model,
                $name $(($($arg: $ty),*) $(-> $ret)?)? { $($how)* }
            }
        )*

        /// The names of the C functions this crate exports for one FMI version, in the order
        /// of their definition: made by the expansion that defines them.
        #[doc(hidden)]
        pub const $list: &[&str] = &[$(stringify!($name)),*];
    };
}

/// One exported function of a version's table, by family; see the [module](self).
#[doc(hidden)]
#[macro_export]
macro_rules! __export_function {
    (
        plain, $v:ident, $marker:ident, $contract:literal, $model:ty,
        $name:ident() -> $ret:ty { $generic:ident }
    ) => {
        $crate::__export_function! {
            @define $v, $contract, $name() -> $ret {
                $crate::$v::abi::$generic()
            }
        }
    };
    (
        forward, $v:ident, $marker:ident, $contract:literal, $model:ty,
        $name:ident($($arg:ident: $ty:ty),*) $(-> $ret:ty)? { $generic:ident }
    ) => {
        $crate::__export_function! {
            @define $v, $contract, $name($($arg: $ty),*) $(-> $ret)? {
                // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
                // upholds the contract the generic function documents.
                unsafe { $crate::$v::abi::$generic::<$model>($($arg),*) }
            }
        }
    };
    (
        shared, $v:ident, $marker:ident, $contract:literal, $model:ty,
        $name:ident { $generic:ident }
    ) => {
        $crate::__export_shared! { $generic, $v, $contract, $name, $model, $crate::$v::$marker }
    };
    (
        values, $v:ident, $marker:ident, $contract:literal, $model:ty,
        $name:ident($instance:ident: $ity:ty $(, $arg:ident: $ty:ty)*) -> $ret:ty {
            $direction:ident $method:ident $call:expr; $vr:ident $nvr:ident $values:ident $n:ident
        }
    ) => {
        $crate::__export_function! {
            @define $v, $contract, $name($instance: $ity $(, $arg: $ty)*) -> $ret {
                // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
                // upholds the contract of `shim::get` / `shim::set`.
                unsafe {
                    $crate::shim::$direction(
                        $instance,
                        $call,
                        ($vr, $nvr),
                        ($values, $n),
                        $crate::fmi::Instance::<$model, $crate::$v::$marker>::$method,
                    )
                }
            }
        }
    };
    (
        unsupported, $v:ident, $marker:ident, $contract:literal, $model:ty,
        $name:ident($instance:ident: $ity:ty $(, $arg:ident: $ty:ty)*) $(-> $ret:ty)? {
            $why:expr
        }
    ) => {
        $crate::__export_function! {
            @define $v, $contract, $name($instance: $ity $(, $arg: $ty)*) $(-> $ret)? {
                $(let _ = $arg;)*
                // SAFETY: the instance is forwarded unchanged; the caller (the FMI master)
                // upholds the contract `unsupported` documents.
                unsafe {
                    $crate::$v::abi::unsupported::<$model>($instance, stringify!($name), $why)
                }
            }
        }
    };
    (
        absent, $v:ident, $marker:ident, $contract:literal, $model:ty,
        $name:ident($instance:ident: $ity:ty $(, $arg:ident: $ty:ty)*) $(-> $ret:ty)? {
            $direction:ident $type_name:literal $vr:ident $nvr:ident $n:ident
        }
    ) => {
        $crate::__export_function! {
            @define $v, $contract, $name($instance: $ity $(, $arg: $ty)*) $(-> $ret)? {
                $(let _ = $arg;)*
                let call = $crate::$v::state::$direction(stringify!($name));
                // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
                // upholds the contract `no_variables_of_type` documents.
                unsafe {
                    $crate::$v::abi::no_variables_of_type::<$model>(
                        $instance, call, $type_name, $vr, $nvr, $n,
                    )
                }
            }
        }
    };
    (
        refused_instantiate, $v:ident, $marker:ident, $contract:literal, $model:ty,
        $name:ident($($arg:ident: $ty:ty),*) $(-> $ret:ty)? {
            $visible:ident $logging_on:ident $environment:ident $logger:ident
        }
    ) => {
        $crate::__export_function! {
            @define $v, $contract, $name($($arg: $ty),*) $(-> $ret)? {
                $(let _ = $arg;)*
                // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
                // upholds the contract `instantiate_other` documents.
                unsafe {
                    $crate::$v::abi::instantiate_other(
                        stringify!($name), $visible, $logging_on, $environment, $logger,
                    )
                }
            }
        }
    };
    (
        @define $v:ident, $contract:literal,
        $name:ident($($arg:ident: $ty:ty),*) $(-> $ret:ty)? { $($body:tt)* }
    ) => {
        #[doc = concat!(
            "`", stringify!($name), "`: the generic implementation in `fmi_runtime::",
            stringify!($v), "::abi` or `fmi_runtime::shim`."
        )]
        ///
        /// # Safety
        #[doc = concat!("The ", $contract, " calling contract.")]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn $name($($arg: $ty),*) $(-> $ret)? {
            $($body)*
        }
    };
}

/// The exported function `$name` of a `shared` entry: the C signature of shim function
/// `$generic` in the types of version `$marker`, forwarding to `shim::$generic`.
#[doc(hidden)]
#[macro_export]
macro_rules! __export_shared {
    (set_debug_logging, $v:ident, $contract:literal, $name:ident, $model:ty, $marker:ty) => {
        $crate::__export_function! {
            @define $v, $contract, $name(
                instance: *mut ::core::ffi::c_void,
                loggingOn: $crate::version::Flag<$marker>,
                nCategories: usize,
                categories: *const *const ::core::ffi::c_char
            ) -> $crate::version::Status<$marker> {
                // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
                // upholds the contract the shim documents.
                unsafe {
                    $crate::shim::set_debug_logging::<$model, $marker>(
                        instance, loggingOn, nCategories, categories,
                    )
                }
            }
        }
    };
    (free_instance, $v:ident, $contract:literal, $name:ident, $model:ty, $marker:ty) => {
        $crate::__export_function! {
            @define $v, $contract, $name(instance: *mut ::core::ffi::c_void) {
                // SAFETY: as above.
                unsafe { $crate::shim::free_instance::<$model, $marker>(instance) }
            }
        }
    };
    (set_fmu_state, $v:ident, $contract:literal, $name:ident, $model:ty, $marker:ty) => {
        $crate::__export_function! {
            @define $v, $contract, $name(
                instance: *mut ::core::ffi::c_void,
                state: *mut ::core::ffi::c_void
            ) -> $crate::version::Status<$marker> {
                // SAFETY: as above.
                unsafe { $crate::shim::set_fmu_state::<$model, $marker>(instance, state) }
            }
        }
    };
    (serialized_fmu_state_size, $v:ident, $contract:literal, $name:ident, $model:ty, $marker:ty) => {
        $crate::__export_function! {
            @define $v, $contract, $name(
                instance: *mut ::core::ffi::c_void,
                state: *mut ::core::ffi::c_void,
                size: *mut usize
            ) -> $crate::version::Status<$marker> {
                // SAFETY: as above.
                unsafe {
                    $crate::shim::serialized_fmu_state_size::<$model, $marker>(instance, state, size)
                }
            }
        }
    };
    // get_fmu_state, free_fmu_state: the instance and a pointer to the master's state
    // variable.
    (@slot $generic:ident, $v:ident, $contract:literal, $name:ident, $model:ty, $marker:ty) => {
        $crate::__export_function! {
            @define $v, $contract, $name(
                instance: *mut ::core::ffi::c_void,
                state: *mut *mut ::core::ffi::c_void
            ) -> $crate::version::Status<$marker> {
                // SAFETY: as above.
                unsafe { $crate::shim::$generic::<$model, $marker>(instance, state) }
            }
        }
    };
    (get_fmu_state, $($rest:tt)*) => {
        $crate::__export_shared! { @slot get_fmu_state, $($rest)* }
    };
    (free_fmu_state, $($rest:tt)*) => {
        $crate::__export_shared! { @slot free_fmu_state, $($rest)* }
    };
    (set_time, $v:ident, $contract:literal, $name:ident, $model:ty, $marker:ty) => {
        $crate::__export_function! {
            @define $v, $contract, $name(
                instance: *mut ::core::ffi::c_void,
                time: f64
            ) -> $crate::version::Status<$marker> {
                // SAFETY: as above.
                unsafe { $crate::shim::set_time::<$model, $marker>(instance, time) }
            }
        }
    };
    (set_continuous_states, $v:ident, $contract:literal, $name:ident, $model:ty, $marker:ty) => {
        $crate::__export_function! {
            @define $v, $contract, $name(
                instance: *mut ::core::ffi::c_void,
                x: *const f64,
                nx: usize
            ) -> $crate::version::Status<$marker> {
                // SAFETY: as above.
                unsafe { $crate::shim::set_continuous_states::<$model, $marker>(instance, x, nx) }
            }
        }
    };
    // get_derivatives, get_event_indicators, get_continuous_states, get_nominals: the
    // instance and a vector to fill (`shim::vector_out` with the call and the instance
    // method of that name).
    (@vector $generic:ident, $v:ident, $contract:literal, $name:ident, $model:ty, $marker:ty) => {
        $crate::__export_function! {
            @define $v, $contract, $name(
                instance: *mut ::core::ffi::c_void,
                values: *mut f64,
                n: usize
            ) -> $crate::version::Status<$marker> {
                // SAFETY: as above.
                unsafe {
                    $crate::shim::vector_out::<$model, $marker>(
                        instance,
                        <$marker as $crate::version::Version>::ME_CALLS.$generic,
                        values,
                        n,
                        $crate::fmi::Instance::<$model, $marker>::$generic,
                    )
                }
            }
        }
    };
    (get_derivatives, $($rest:tt)*) => {
        $crate::__export_shared! { @vector get_derivatives, $($rest)* }
    };
    (get_event_indicators, $($rest:tt)*) => {
        $crate::__export_shared! { @vector get_event_indicators, $($rest)* }
    };
    (get_continuous_states, $($rest:tt)*) => {
        $crate::__export_shared! { @vector get_continuous_states, $($rest)* }
    };
    (get_nominals, $($rest:tt)*) => {
        $crate::__export_shared! { @vector get_nominals, $($rest)* }
    };
    // exit_initialization_mode, terminate, reset, enter_event_mode,
    // enter_continuous_time_mode: the instance alone.
    ($generic:ident, $v:ident, $contract:literal, $name:ident, $model:ty, $marker:ty) => {
        $crate::__export_function! {
            @define $v, $contract, $name(
                instance: *mut ::core::ffi::c_void
            ) -> $crate::version::Status<$marker> {
                // SAFETY: as above.
                unsafe { $crate::shim::$generic::<$model, $marker>(instance) }
            }
        }
    };
}
