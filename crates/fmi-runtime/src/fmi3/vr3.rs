//! FMI 3.0 value references, looked up in constant time.
//!
//! FMI 3.0 gives every variable one value reference (an array is one variable, FMI 3.0
//! §2.4.7); the table's numbering is [`model_description::fmi3_vr_of_index`]: `time` is
//! [`FMI3_TIME_VR`] = 0 and `variables[i]` is `i + 1`. The model's methods take the FMI 2.0
//! per-type value references of the elements (`crate::index`), so the runtime needs,
//! for each FMI 3.0 value reference, the per-type value reference of its element 0: the
//! elements of `variables[i]` are `first[i]`, `first[i] + 1`, …, `first[i] + count − 1`.
//! [`export_fmi3!`](crate::export_fmi3) computes that table at compile time
//! ([`vr3_index!`](crate::vr3_index)); it lives in read-only memory and is shared by every
//! instance and thread.

use model_description::{FMI3_TIME_VR, Interface, Var};

/// The FMI 3.0 value-reference table of one interface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Vr3Index {
    pub interface: &'static Interface,
    /// `first[i]`: the per-type value reference of element 0 of `variables[i]`.
    pub first: &'static [u32],
}

/// What an FMI 3.0 value reference is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Target {
    /// The independent variable `time`.
    Time,
    /// `variables[index]`, whose elements are the per-type value references
    /// `first .. first + var.count()`.
    Variable { index: usize, var: &'static Var, first: u32 },
}

/// `first[i]` for every variable (a compile error in a `const` unless `N` is the number of
/// variables).
pub const fn first_vrs<const N: usize>(interface: &Interface) -> [u32; N] {
    assert!(N == interface.variables.len(), "N must be the number of variables");
    let mut out = [0u32; N];
    let mut i = 0;
    while i < N {
        out[i] = interface.vr_of_index(i);
        i += 1;
    }
    out
}

/// The [`Vr3Index`] of a constant `&'static` [`Interface`], as a constant expression (the
/// argument must not depend on generic parameters). [`crate::export_fmi3!`] uses it.
#[macro_export]
macro_rules! vr3_index {
    ($interface:expr) => {
        $crate::fmi3::vr3::Vr3Index {
            interface: $interface,
            first: &$crate::fmi3::vr3::first_vrs::<{ $interface.variables.len() }>($interface),
        }
    };
}

impl Vr3Index {
    /// What `vr` is, if anything.
    #[inline]
    pub fn target(&self, vr: u32) -> Option<Target> {
        if vr == FMI3_TIME_VR {
            return Some(Target::Time);
        }
        let (index, var) = self.interface.variable_of_vr3(vr)?;
        Some(Target::Variable { index, var, first: self.first[index] })
    }

    /// Checks the table against the interface: `first[i]` is `vr_of_index(i)` for every
    /// variable, and every FMI 3.0 value reference resolves to the variable the table
    /// numbering gives it. (For tests; the `const` construction makes it true by design.)
    pub fn agrees_with_interface(&self) -> Result<(), String> {
        let iface = self.interface;
        if self.first.len() != iface.variables.len() {
            return Err(format!(
                "{} entries for {} variables",
                self.first.len(),
                iface.variables.len()
            ));
        }
        for (i, v) in iface.variables.iter().enumerate() {
            let vr = iface.vr3(v.name);
            match self.target(vr) {
                Some(Target::Variable { index, var, first })
                    if index == i && std::ptr::eq(var, v) && first == iface.vr_of_index(i) => {}
                other => return Err(format!("{}: vr {vr} resolves to {other:?}", v.name)),
            }
        }
        let beyond = iface.variables.len() as u32 + 1;
        match self.target(beyond) {
            None => Ok(()),
            Some(t) => Err(format!("vr {beyond} beyond the table resolves to {t:?}")),
        }
    }
}

/// A model with the compile-time FMI 3.0 value-reference table of `Model::INTERFACE`
/// (implemented by [`crate::export_fmi3!`]).
pub trait Indexed3: crate::index::Indexed {
    const VR3_INDEX: &'static Vr3Index;
}
