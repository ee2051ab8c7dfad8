//! The variable table bound to a model: how the model reads and writes each variable.
//!
//! An FMU crate lists one [`Binding`] per variable of its [`Interface`], in table order: the
//! variable's name, a getter and (for what the master may set) a setter, each taking the
//! element index. [`real_slots`] (and [`integer_slots`], [`boolean_slots`]) turns that list into one [`Slot`] per value reference of a base
//! type, at compile time, checking that the list follows the table (same names, same order,
//! same base types, nothing missing). The model's `get_real(vr)` is then
//! `REAL[vr].get(self)`, and `set_real(vr, value)` is `REAL[vr].store(self, value, …)`: one bounds check, one load and one call, whatever the number of
//! variables.
//!
//! So a variable is declared once (its row in the table), bound once (its row here) and
//! stored once (its field): the value references, the array lengths and the order come from
//! the table, and nothing else restates them. The binding lives in this crate, next to the
//! table it follows, because every FMU crate needs it and it knows nothing of FMI versions
//! or of any model: `M` is the model type, `E` its error type.
//!
//! ```
//! use model_description::binding::{Binding, Slot, real_slots};
//! use model_description::{BaseType, Capabilities, DefaultExperiment, Interface, Var};
//!
//! struct Lamp { brightness: [f64; 2], on: bool }
//!
//! const LAMP: Interface = Interface {
//!     model_name: "lamp", model_identifier: "lamp", description: "", author: "",
//!     version: "1", units: &[], log_categories: &[],
//!     default_experiment: DefaultExperiment {
//!         start_time: 0.0, stop_time: None, tolerance: None, step_size: 1.0,
//!     },
//!     capabilities: Capabilities::RUNTIME,
//!     step_refusals: &[],
//!     variables: &[Var::real("brightness").array(2).input(), Var::boolean("on").output()],
//! };
//!
//! type Bind = Binding<Lamp>;
//! const BINDINGS: &[Bind] = &[
//!     Bind::real("brightness", |m, i| m.brightness[i], |m, i, v| m.brightness[i] = v)
//!         .domain(|v| if (0.0..=1.0).contains(&v) { Ok(()) } else { Err("must be in [0, 1]") }),
//!     Bind::boolean_out("on", |m, _| m.on),
//! ];
//! const REAL: [Slot<Lamp, f64>; LAMP.count(BaseType::Real)] = real_slots(&LAMP, BINDINGS);
//!
//! let mut lamp = Lamp { brightness: [0.0; 2], on: true };
//! REAL[1].store(&mut lamp, 0.5, &LAMP, |why| why).unwrap();
//! assert_eq!(REAL[1].get(&lamp), 0.5);
//! assert_eq!(REAL[1].var, 0);
//! assert_eq!(REAL[1].element, 1);
//! let why = REAL[0].store(&mut lamp, 2.0, &LAMP, |why| why).unwrap_err();
//! assert_eq!(why, "brightness[1] = 2 is refused: must be in [0, 1]");
//! ```

use crate::interface::{BaseType, Causality, Interface, Var, Variability, str_eq};

/// Reads element `i` (0-based; 0 for a scalar) of a variable from the model.
pub type Getter<M, T> = fn(&M, usize) -> T;
/// Stores element `i` of a variable in the model. It cannot fail: a value the model refuses
/// is refused by the variable's [`Domain`] (Reals) or declared range (Integers) first.
pub type Setter<M, T> = fn(&mut M, usize, T);
/// A Real value's domain as the model needs it, where that is wider than (or cannot be said
/// by) the declared `[min, max]`: `Err(why)` completes "`<name> = <value>` is refused: …"
/// (e.g. "must be > 0"). An Integer's domain is its declared `[min, max]`.
pub type Domain<T> = fn(T) -> Result<(), &'static str>;

/// How the model reads and writes one variable, by base type. The setter is `None` for what
/// the master can never set (outputs, calculated parameters).
pub enum Access<M> {
    Real(Getter<M, f64>, Option<Setter<M, f64>>, Option<Domain<f64>>),
    Integer(Getter<M, i32>, Option<Setter<M, i32>>),
    Boolean(Getter<M, bool>, Option<Setter<M, bool>>),
}

/// One variable of the table, bound to the model's accessors.
pub struct Binding<M> {
    /// The variable's name in the table (checked at compile time by [`real_slots`] and its
    /// siblings).
    pub name: &'static str,
    pub access: Access<M>,
}

impl<M> Binding<M> {
    /// A Real variable the master may set.
    pub const fn real(name: &'static str, get: Getter<M, f64>, set: Setter<M, f64>) -> Self {
        Binding { name, access: Access::Real(get, Some(set), None) }
    }
    /// A Real variable the master only reads.
    pub const fn real_out(name: &'static str, get: Getter<M, f64>) -> Self {
        Binding { name, access: Access::Real(get, None, None) }
    }
    /// An Integer variable the master may set.
    pub const fn integer(name: &'static str, get: Getter<M, i32>, set: Setter<M, i32>) -> Self {
        Binding { name, access: Access::Integer(get, Some(set)) }
    }
    /// An Integer variable the master only reads.
    pub const fn integer_out(name: &'static str, get: Getter<M, i32>) -> Self {
        Binding { name, access: Access::Integer(get, None) }
    }
    /// A Boolean variable the master may set.
    pub const fn boolean(name: &'static str, get: Getter<M, bool>, set: Setter<M, bool>) -> Self {
        Binding { name, access: Access::Boolean(get, Some(set)) }
    }
    /// A Boolean variable the master only reads.
    pub const fn boolean_out(name: &'static str, get: Getter<M, bool>) -> Self {
        Binding { name, access: Access::Boolean(get, None) }
    }
    /// This Real variable with the model's own rule for one value (see [`Domain`]).
    pub const fn domain(self, rule: Domain<f64>) -> Self {
        match self.access {
            Access::Real(get, set, _) => {
                Binding { name: self.name, access: Access::Real(get, set, Some(rule)) }
            }
            _ => panic!("domain() is for a Real variable"),
        }
    }
}

/// What one value reference of a base type is and how to reach it: built by [`real_slots`]
/// and its siblings.
pub struct Slot<M, T> {
    pub getter: Getter<M, T>,
    pub setter: Option<Setter<M, T>>,
    pub domain: Option<Domain<T>>,
    /// Index of the variable in `Interface::variables`.
    pub var: u16,
    /// Element of the variable (0 for a scalar).
    pub element: u16,
}

impl<M, T> Clone for Slot<M, T> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<M, T> Copy for Slot<M, T> {}

impl<M, T> Slot<M, T> {
    /// The value of this element.
    #[inline(always)]
    pub fn get(&self, model: &M) -> T {
        (self.getter)(model, self.element as usize)
    }

    /// Store a value in this element (the setter alone: see [`Slot::check`]); `None` if the
    /// variable has no setter.
    #[inline(always)]
    pub fn set(&self, model: &mut M, value: T) -> Option<()> {
        self.setter.map(|set| set(model, self.element as usize, value))
    }

    /// The model's own rule for one value of this element (`Ok` where there is none).
    #[inline(always)]
    pub fn check(&self, value: T) -> Result<(), &'static str> {
        match self.domain {
            Some(rule) => rule(value),
            None => Ok(()),
        }
    }

    /// The variable of this element in `interface`.
    pub fn variable<'a>(&self, interface: &'a Interface) -> &'a Var {
        &interface.variables[self.var as usize]
    }
}

impl<M> Slot<M, f64> {
    /// May `value` be stored in this element, by the model's own rule (see [`Domain`])? The
    /// setters' check, without a message. (Finiteness is the runtime's check, before any
    /// setter; a rule written as a comparison, `v >= 0.0`, refuses NaN as well.)
    #[inline(always)]
    pub fn accepts(&self, value: f64) -> bool {
        self.domain.is_none_or(|rule| rule(value).is_ok())
    }

    /// Why `value` cannot be stored in this element (see [`Slot::accepts`]); `None` when it
    /// may be stored.
    #[inline]
    pub fn refusal(&self, interface: &Interface, value: f64) -> Option<String> {
        let why = self.check(value).err()?;
        Some(self.refused(interface, &Num(value).to_string(), why))
    }

    /// Why `value` is not a valid value of this element at all: not finite, outside the
    /// declared `[min, max]` (the runtime's check before any setter), or outside the model's
    /// own rule. `None` when it is valid. The check of a value that came through neither
    /// (a restored state).
    pub fn invalid(&self, interface: &Interface, value: f64) -> Option<String> {
        let var = self.variable(interface);
        let why = if !value.is_finite() {
            "must be finite".to_string()
        } else if var.min.is_some_and(|min| value < min) || var.max.is_some_and(|max| value > max) {
            let bound =
                |b: Option<f64>, none: &str| b.map_or(none.to_string(), |b| Num(b).to_string());
            format!("must be in [{}, {}]", bound(var.min, "-inf"), bound(var.max, "inf"))
        } else {
            return self.refusal(interface, value);
        };
        Some(self.refused(interface, &Num(value).to_string(), &why))
    }

    /// Store `value` in this element if the setters' check accepts it (see
    /// [`Slot::accepts`]); otherwise, or without a setter, `Err` with `refused` of the message.
    #[inline(always)]
    pub fn store<E>(
        &self,
        model: &mut M,
        value: f64,
        interface: &Interface,
        refused: impl FnOnce(String) -> E,
    ) -> Result<(), E> {
        match self.setter {
            Some(set) if self.accepts(value) => {
                set(model, self.element as usize, value);
                Ok(())
            }
            _ => Err(refused(self.why_not(interface, value))),
        }
    }

    #[cold]
    fn why_not(&self, interface: &Interface, value: f64) -> String {
        match self.setter {
            None => self.cannot_set(interface),
            Some(_) => self.refusal(interface, value).unwrap_or_default(),
        }
    }
}

impl<M> Slot<M, i32> {
    /// Why `value` cannot be stored in this element: outside the declared `[min, max]` (an
    /// Integer's domain). `None` when it may be stored.
    #[inline]
    pub fn refusal(&self, interface: &Interface, value: i32) -> Option<String> {
        let var = self.variable(interface);
        let v = f64::from(value);
        if var.min.is_none_or(|min| v >= min) && var.max.is_none_or(|max| v <= max) {
            return None;
        }
        let bound = |b: Option<f64>, none: &str| b.map_or(none.to_string(), |b| format!("{b}"));
        let range = format!("{}..={}", bound(var.min, "-inf"), bound(var.max, "inf"));
        Some(self.refused(interface, &value.to_string(), &format!("must be in {range}")))
    }

    /// Store `value` in this element if it lies within the declared `[min, max]`;
    /// otherwise, or without a setter, `Err` with `refused` of the message.
    #[inline(always)]
    pub fn store<E>(
        &self,
        model: &mut M,
        value: i32,
        interface: &Interface,
        refused: impl FnOnce(String) -> E,
    ) -> Result<(), E> {
        match (self.setter, self.refusal(interface, value)) {
            (Some(set), None) => {
                set(model, self.element as usize, value);
                Ok(())
            }
            (None, _) => Err(refused(self.cannot_set(interface))),
            (Some(_), Some(why)) => Err(refused(why)),
        }
    }
}

impl<M> Slot<M, bool> {
    /// Store `value` in this element; without a setter, `Err` with `refused` of the message.
    #[inline(always)]
    pub fn store<E>(
        &self,
        model: &mut M,
        value: bool,
        interface: &Interface,
        refused: impl FnOnce(String) -> E,
    ) -> Result<(), E> {
        match self.setter {
            Some(set) => {
                set(model, self.element as usize, value);
                Ok(())
            }
            None => Err(refused(self.cannot_set(interface))),
        }
    }
}

impl<M, T> Slot<M, T> {
    #[cold]
    fn cannot_set(&self, interface: &Interface) -> String {
        let name = self.variable(interface).element_name(self.element.into());
        format!("{name} cannot be set: it is neither an input nor a parameter")
    }

    #[cold]
    fn refused(&self, interface: &Interface, value: &str, why: &str) -> String {
        let name = self.variable(interface).element_name(self.element.into());
        format!("{name} = {value} is refused: {why}")
    }
}

/// The first settable element of `model` whose value is not valid (see [`Slot::invalid`];
/// for an Integer [`Slot::refusal`]), as the refusal message: the check of a state that did
/// not come through the runtime and the setters (restored bytes). `None` when every value
/// is valid.
pub fn first_refusal<M>(
    interface: &Interface,
    reals: &[Slot<M, f64>],
    integers: &[Slot<M, i32>],
    model: &M,
) -> Option<String> {
    let settable = |s: &&Slot<M, f64>| s.setter.is_some();
    let real = reals.iter().filter(settable).find_map(|s| s.invalid(interface, s.get(model)));
    real.or_else(|| {
        integers
            .iter()
            .filter(|s| s.setter.is_some())
            .find_map(|s| s.refusal(interface, s.get(model)))
    })
}

/// The first element the model computes (a Real without a setter: calculated parameters,
/// outputs, locals) whose value in `model` is not finite, by its element name (`theta[3]`):
/// the check that nothing derived from a state is NaN or infinite, derived from the table so
/// that a new output is covered without being listed. Calculated parameters come first (they
/// depend on the parameters alone, and the outputs are computed from them: no eigenvalues of
/// a non-finite matrix are asked for), then the rest, each in table order; only the first
/// failure is evaluated past.
pub fn first_non_finite<M>(
    interface: &Interface,
    reals: &[Slot<M, f64>],
    model: &M,
) -> Option<String> {
    let computed = reals.iter().filter(|s| s.setter.is_none());
    let calculated = |s: &&Slot<M, f64>| {
        matches!(s.variable(interface).causality, Causality::CalculatedParameter)
    };
    computed
        .clone()
        .filter(calculated)
        .chain(computed.filter(|s| !calculated(s)))
        .find(|s| !s.get(model).is_finite())
        .map(|s| s.variable(interface).element_name(s.element.into()))
}

/// A number for a message: [`crate::text::Num`], the one formatter of the messages of the
/// tables, the models and the runtimes.
pub use crate::text::Num;

const fn unbound<M, T>(_: &M, _: usize) -> T {
    unreachable!()
}

/// May the master ever set this variable (an input or a parameter)? Then it needs a setter.
const fn settable(var: &Var) -> bool {
    matches!(var.causality, Causality::Input | Causality::Parameter)
        && !matches!(var.variability, Variability::Constant)
}

/// One const fn per base type: the same loop, a different `Access` variant.
macro_rules! slots_fn {
    ($name:ident, $ty:ty, $base:ident, $pattern:pat => ($getter:ident, $setter:ident, $domain:expr)) => {
        #[doc = concat!(
            "The [`Slot`]s of the ", stringify!($base), " value references of `interface` ",
            "(`N` = `interface.count(BaseType::", stringify!($base), ")`), from its bindings in ",
            "table order. A compile error in a `const` if a binding's name, base type or ",
            "settability differs from its row of the table, or a row has no binding."
        )]
        pub const fn $name<M, const N: usize>(
            interface: &Interface,
            bindings: &[Binding<M>],
        ) -> [Slot<M, $ty>; N] {
            let vars = interface.variables;
            assert!(bindings.len() == vars.len(), "one binding per variable of the table");
            assert!(N == interface.count(BaseType::$base), "N is the number of value references");
            assert!(vars.len() <= u16::MAX as usize, "too many variables for a u16 index");
            let empty =
                Slot { getter: unbound::<M, $ty>, setter: None, domain: None, var: 0, element: 0 };
            let mut out = [empty; N];
            let mut vr = 0;
            let mut i = 0;
            while i < vars.len() {
                assert!(str_eq(bindings[i].name, vars[i].name), "a binding out of table order");
                let is_type = matches!(vars[i].ty, BaseType::$base);
                if let $pattern = bindings[i].access {
                    assert!(is_type, "a binding of another base type than its variable");
                    assert!(
                        $setter.is_some() == settable(&vars[i]),
                        "an input or parameter needs a setter, anything else must not have one"
                    );
                    let n = vars[i].count();
                    assert!(n <= u16::MAX as u32, "an array too long for a u16 element index");
                    let mut e = 0;
                    while e < n {
                        out[vr] = Slot {
                            getter: $getter,
                            setter: $setter,
                            domain: $domain,
                            var: i as u16,
                            element: e as u16,
                        };
                        vr += 1;
                        e += 1;
                    }
                } else {
                    assert!(!is_type, "a binding of another base type than its variable");
                }
                i += 1;
            }
            out
        }
    };
}

slots_fn!(real_slots, f64, Real, Access::Real(get, set, domain) => (get, set, domain));
slots_fn!(integer_slots, i32, Integer, Access::Integer(get, set) => (get, set, None));
slots_fn!(boolean_slots, bool, Boolean, Access::Boolean(get, set) => (get, set, None));

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{BaseType, Capabilities, DefaultExperiment, Var};

    /// A sensor: a gain set by the master, a calculated parameter and outputs derived from it.
    struct Sensor {
        gain: f64,
        reading: [f64; 2],
    }

    const SENSOR: Interface = Interface {
        model_name: "sensor",
        model_identifier: "sensor",
        description: "",
        author: "",
        version: "1",
        units: &[],
        log_categories: &[],
        default_experiment: DefaultExperiment {
            start_time: 0.0,
            stop_time: None,
            tolerance: None,
            step_size: 1.0,
        },
        capabilities: Capabilities::RUNTIME,
        step_refusals: &[],
        variables: &[
            Var::real("reading").array(2).output(),
            Var::real("gain").fixed_parameter(),
            Var::real("inverse_gain").causality(Causality::CalculatedParameter),
        ],
    };

    type Bind = Binding<Sensor>;
    const BINDINGS: &[Bind] = &[
        Bind::real_out("reading", |m, i| m.reading[i] * m.gain),
        Bind::real("gain", |m, _| m.gain, |m, _, v| m.gain = v),
        Bind::real_out("inverse_gain", |m, _| 1.0 / m.gain),
    ];
    const REAL: [Slot<Sensor, f64>; SENSOR.count(BaseType::Real)] = real_slots(&SENSOR, BINDINGS);

    #[test]
    fn the_non_finite_check_covers_every_computed_real_calculated_parameters_first() {
        let check = |gain: f64, reading: [f64; 2]| {
            first_non_finite(&SENSOR, &REAL, &Sensor { gain, reading })
        };
        assert_eq!(check(2.0, [1.0, 3.0]), None);
        assert_eq!(check(2.0, [1.0, f64::NAN]).as_deref(), Some("reading[2]"));
        // 1/0 is infinite: the calculated parameter is named, although the output comes first
        // in the table (and the outputs are then 0 · reading, finite).
        assert_eq!(check(0.0, [1.0, 3.0]).as_deref(), Some("inverse_gain"));
        // What the master sets is not this check's (it has its own, `first_refusal`).
        assert_eq!(check(f64::INFINITY, [0.0, 0.0]).as_deref(), Some("reading[1]"));
    }
}
