//! Constant-time value-reference lookup: the variable table of a model, indexed by value
//! reference per base type, computed at compile time.
//!
//! [`Interface::lookup`] scans the variable table; a runtime would do that for every
//! element of every get/set call. Instead the export macro of a version module builds, with
//! [`vr_index!`](crate::vr_index), as a `const` of the FMU crate, one [`Slot`] per value
//! reference of each base type: which variable and element it is, and in which
//! [`Phase`]s it may be set (the rule of [`crate::access::may_set_in`], evaluated once per
//! variable and phase at compile time).
//! The tables live in read-only memory: nothing is allocated, nothing is mutable, and they
//! are shared by every instance and thread.
//!
//! A value reference is valid for a base type exactly when it is below the type's count,
//! so a lookup is one bounds check and one load.
//!
//! These per-type value references are FMI 2.0's, and the ones every [`Model`] method takes.
//! FMI 3.0 gives each variable one value reference of its own (an array is one variable);
//! its runtime maps those onto a variable of the table and from there onto the per-type
//! range of its elements here, so both versions share this index and its settable masks.

use model_description::{BaseType, Interface, Var};

use crate::Model;
use crate::access::{Phase, may_set, may_set_in};

/// What one value reference of a base type is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Slot {
    /// Index of the variable in `Interface::variables`.
    pub var: u16,
    /// Element of the variable (0 for a scalar).
    pub element: u16,
    /// The [`Phase::bit`]s of the phases in which it may be set.
    pub settable: u8,
    /// The bits of `settable` if the variable has neither `min` nor `max` (else 0): in
    /// these phases every finite value is accepted without looking at the variable
    /// ([`VrIndex::plain`]).
    pub plain: u8,
}

impl Slot {
    const EMPTY: Slot = Slot { var: 0, element: 0, settable: 0, plain: 0 };
}

/// The value-reference index of one interface: a [`Slot`] per value reference, per base type.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VrIndex {
    pub interface: &'static Interface,
    pub real: &'static [Slot],
    pub integer: &'static [Slot],
    pub boolean: &'static [Slot],
    pub string: &'static [Slot],
}

/// The phases in which a variable may be set, as a mask of [`Phase::bit`]s.
pub const fn settable_mask(var: &Var) -> u8 {
    let mut mask = 0u8;
    let mut i = 0;
    while i < Phase::ALL.len() {
        if may_set_in(var, Phase::ALL[i]) {
            mask |= Phase::ALL[i].bit();
        }
        i += 1;
    }
    mask
}

/// The slots of the `N` value references of base type `ty` (a compile error in a `const`
/// unless `N` is `interface.count(ty)`).
pub const fn slots<const N: usize>(interface: &Interface, ty: BaseType) -> [Slot; N] {
    assert!(N == interface.count(ty), "N must be the number of value references of the type");
    let vars = interface.variables;
    assert!(vars.len() <= u16::MAX as usize, "too many variables for a u16 index");
    let mut out = [Slot::EMPTY; N];
    let mut vr = 0;
    let mut i = 0;
    while i < vars.len() {
        if vars[i].ty as u8 == ty as u8 {
            let settable = settable_mask(&vars[i]);
            let unbounded = vars[i].min.is_none() && vars[i].max.is_none();
            let plain = if unbounded { settable } else { 0 };
            let n = vars[i].count();
            assert!(n <= u16::MAX as u32, "an array too long for a u16 element index");
            let mut e = 0;
            while e < n {
                out[vr] = Slot { var: i as u16, element: e as u16, settable, plain };
                vr += 1;
                e += 1;
            }
        }
        i += 1;
    }
    out
}

/// The [`VrIndex`] of a constant `&'static` [`Interface`], as a constant expression:
/// `const INDEX: VrIndex = fmi_runtime::vr_index!(&INTERFACE);` (the argument must not
/// depend on generic parameters; `<MyModel as Model>::INTERFACE` for a concrete `MyModel` is
/// fine). The export macros of the version modules use it.
#[macro_export]
macro_rules! vr_index {
    ($interface:expr) => {
        $crate::index::VrIndex {
            interface: $interface,
            real: &$crate::index::slots::<
                { $interface.count($crate::model_description::BaseType::Real) },
            >($interface, $crate::model_description::BaseType::Real),
            integer: &$crate::index::slots::<
                { $interface.count($crate::model_description::BaseType::Integer) },
            >($interface, $crate::model_description::BaseType::Integer),
            boolean: &$crate::index::slots::<
                { $interface.count($crate::model_description::BaseType::Boolean) },
            >($interface, $crate::model_description::BaseType::Boolean),
            string: &$crate::index::slots::<
                { $interface.count($crate::model_description::BaseType::String) },
            >($interface, $crate::model_description::BaseType::String),
        }
    };
}

impl VrIndex {
    /// The slots of a base type.
    #[inline]
    pub const fn of(&self, ty: BaseType) -> &'static [Slot] {
        match ty {
            BaseType::Real => self.real,
            BaseType::Integer => self.integer,
            BaseType::Boolean => self.boolean,
            BaseType::String => self.string,
        }
    }

    /// The slot of a value reference of a base type, if there is one.
    #[inline]
    pub fn slot(&self, ty: BaseType, vr: u32) -> Option<&'static Slot> {
        self.of(ty).get(vr as usize)
    }

    /// Whether a setter call may store its numbers without a closer look: every value
    /// reference is one of base type `ty`, may be set in the phase of `phase_bit`
    /// ([`Phase::bit`], 0 for none) and has no `min`/`max`, and every value is finite. Per
    /// element one load, one bit test and one finiteness test. `false` says only that the
    /// full checks must decide (they name the refused element, or accept a value within its
    /// `min`/`max`); it refuses nothing.
    #[inline]
    pub fn plain(
        &self,
        ty: BaseType,
        phase_bit: u8,
        vrs: &[u32],
        values: impl Iterator<Item = f64>,
    ) -> bool {
        let slots = self.of(ty);
        vrs.iter().zip(values).all(|(&vr, x)| {
            slots.get(vr as usize).is_some_and(|s| s.plain & phase_bit != 0) && x.is_finite()
        })
    }

    /// The variable and element of a value reference (what [`Interface::lookup`] finds by
    /// scanning the table).
    #[inline]
    pub fn lookup(&self, ty: BaseType, vr: u32) -> Option<(&'static Var, u32)> {
        self.slot(ty, vr).map(|s| (&self.interface.variables[s.var as usize], u32::from(s.element)))
    }

    /// Checks this index against its interface: every value reference of every base type
    /// resolves to what [`Interface::lookup`] finds, with the settable phases of
    /// [`crate::access::may_set`], and none beyond. (For tests; the `const` construction
    /// makes it true by design.)
    pub fn agrees_with_interface(&self) -> Result<(), String> {
        let interface = self.interface;
        for ty in [BaseType::Real, BaseType::Integer, BaseType::Boolean, BaseType::String] {
            let n = interface.count(ty);
            if self.of(ty).len() != n {
                return Err(format!(
                    "{ty:?}: {} slots for {n} value references",
                    self.of(ty).len()
                ));
            }
            for vr in 0..n as u32 + 3 {
                let scanned = interface.lookup(ty, vr);
                let indexed = self.lookup(ty, vr);
                let same = match (scanned, indexed) {
                    (None, None) => true,
                    (Some((a, ea)), Some((b, eb))) => std::ptr::eq(a, b) && ea == eb,
                    _ => false,
                };
                if !same {
                    return Err(format!(
                        "{ty:?} vr {vr}: the table scan gives {scanned:?}, the index {indexed:?}"
                    ));
                }
                if let (Some((var, _)), Some(slot)) = (scanned, self.slot(ty, vr)) {
                    let unbounded = var.min.is_none() && var.max.is_none();
                    if slot.plain != if unbounded { slot.settable } else { 0 } {
                        return Err(format!(
                            "{ty:?} vr {vr} ({}): plain bits {:#b}, settable {:#b}, min {:?}, \
                             max {:?}",
                            var.name, slot.plain, slot.settable, var.min, var.max
                        ));
                    }
                    for phase in Phase::ALL {
                        let rule = may_set(var, Some(phase), phase.name()).is_ok();
                        if rule != (slot.settable & phase.bit() != 0) {
                            return Err(format!(
                                "{ty:?} vr {vr} ({}): settable in {} is {rule} by the rule, \
                                 not by the index",
                                var.name,
                                phase.name()
                            ));
                        }
                    }
                }
            }
        }
        Ok(())
    }
}

/// A model with the compile-time [`VrIndex`] of `Model::INTERFACE` (the export macro of a
/// version module implements it, with [`vr_index!`](crate::vr_index)).
pub trait Indexed: Model {
    const VR_INDEX: &'static VrIndex;
}

#[cfg(test)]
mod tests {
    use model_description::{
        Capabilities, Causality, DefaultExperiment, Initial, STANDARD_LOG_CATEGORIES, Start,
        Variability,
    };

    use super::*;

    /// A variable of every kind the access rules distinguish, interleaving the base types.
    const T: Interface = Interface {
        model_name: "t",
        model_identifier: "t",
        description: "",
        author: "",
        version: "0",
        units: &[],
        log_categories: STANDARD_LOG_CATEGORIES,
        default_experiment: DefaultExperiment {
            start_time: 0.0,
            stop_time: None,
            tolerance: None,
            step_size: 1e-3,
        },
        capabilities: Capabilities::RUNTIME,
        step_refusals: &[],
        variables: &[
            Var::real("u").array(3).input().start(Start::Real(&[0.0])),
            Var::integer("n").fixed_parameter().start(Start::Integer(&[1])),
            Var::real("w").input(),
            Var::boolean("b").array(2).input().start(Start::Boolean(&[false])),
            Var::real("g").tunable_parameter().start(Start::Real(&[1.0])),
            Var::real("k").array(2).fixed_parameter().start(Start::Real(&[1.0])),
            Var::string("s").tunable_parameter().start(Start::String(&["x"])),
            Var::real("y").array(4).output(),
            Var::real("c").variability(Variability::Constant).start(Start::Real(&[1.0])),
            Var::real("p")
                .causality(Causality::CalculatedParameter)
                .variability(Variability::Fixed),
            Var::real("z").initial(Initial::Approx).start(Start::Real(&[0.0])),
            Var::integer("m").array(2).output(),
            Var::real("t").causality(Causality::Independent),
        ],
    };
    const INDEX: VrIndex = crate::vr_index!(&T);

    #[test]
    fn the_index_agrees_with_the_table_scan_for_every_value_reference_and_state() {
        assert_eq!(INDEX.agrees_with_interface(), Ok(()));
        assert_eq!(
            [INDEX.real.len(), INDEX.integer.len(), INDEX.boolean.len(), INDEX.string.len()],
            [
                T.count(BaseType::Real),
                T.count(BaseType::Integer),
                T.count(BaseType::Boolean),
                T.count(BaseType::String)
            ]
        );
        for (var, element, vr) in T.scalars() {
            let (found, e) = INDEX.lookup(var.ty, vr).expect("every scalar has a slot");
            assert!(std::ptr::eq(found, var) && e == element, "{} vr {vr}", var.name);
        }
    }

    #[test]
    fn unknown_and_wrong_type_value_references_have_no_slot() {
        // Real vr 14 exists (t); Integer 3, Boolean 2, String 1 do not.
        assert_eq!(INDEX.lookup(BaseType::Real, 14).map(|(v, e)| (v.name, e)), Some(("t", 0)));
        assert!(INDEX.lookup(BaseType::Real, 15).is_none());
        assert!(INDEX.lookup(BaseType::Integer, 3).is_none());
        assert!(INDEX.lookup(BaseType::Boolean, 2).is_none());
        assert!(INDEX.lookup(BaseType::String, 1).is_none());
        assert!(INDEX.lookup(BaseType::Real, u32::MAX).is_none());
        // The same number is a different variable per type.
        assert_eq!(INDEX.lookup(BaseType::Integer, 1).map(|(v, e)| (v.name, e)), Some(("m", 0)));
        assert_eq!(INDEX.lookup(BaseType::Real, 1).map(|(v, e)| (v.name, e)), Some(("u", 1)));
    }

    #[test]
    fn only_a_finite_value_of_a_variable_without_bounds_settable_now_is_plain() {
        const BOUNDED: Interface = Interface {
            variables: &[
                Var::real("u").array(2).input().start(Start::Real(&[0.0])),
                Var::real("d").input().min(0.0).start(Start::Real(&[0.0])),
                Var::real("y").output(),
            ],
            ..T
        };
        const B: VrIndex = crate::vr_index!(&BOUNDED);
        assert_eq!(B.agrees_with_interface(), Ok(()));
        let stepping = Phase::Stepping.bit();
        let plain =
            |vrs: &[u32], xs: &[f64], bit| B.plain(BaseType::Real, bit, vrs, xs.iter().copied());
        assert!(plain(&[1, 0, 1], &[1.0, -2.0, 3e300], stepping));
        assert!(plain(&[], &[], 0), "an empty call");
        assert!(!plain(&[0, 1], &[1.0, f64::NAN], stepping), "not finite");
        assert!(!plain(&[0], &[f64::INFINITY], stepping), "not finite");
        assert!(!plain(&[0, 2], &[1.0, 1.0], stepping), "d has a min");
        assert!(!plain(&[3], &[1.0], stepping), "y is an output");
        assert!(!plain(&[4], &[1.0], stepping), "no vr 4");
        assert!(!plain(&[0], &[1.0], 0), "a state in which nothing may be set");
        assert!(!B.plain(BaseType::Integer, stepping, &[0], [1.0].into_iter()), "no Integer");
    }

    #[test]
    fn settable_masks_follow_the_access_rules() {
        let mask = |name: &str| {
            let i = T.variables.iter().position(|v| v.name == name).unwrap();
            settable_mask(&T.variables[i])
        };
        let bits = |phases: &[Phase]| phases.iter().fold(0u8, |m, p| m | p.bit());
        use Phase::*;
        assert_eq!(mask("u"), bits(&[Instantiated, Initialization, Stepping, ContinuousTime]));
        assert_eq!(mask("w"), bits(&[Initialization, Stepping, ContinuousTime]));
        assert_eq!(mask("n"), bits(&[Instantiated, Initialization]));
        assert_eq!(mask("g"), bits(&[Instantiated, Initialization, Stepping]));
        assert_eq!(mask("z"), bits(&[Instantiated]));
        for never in ["y", "c", "p", "t", "m"] {
            assert_eq!(mask(never), 0, "{never}");
        }
    }
}
