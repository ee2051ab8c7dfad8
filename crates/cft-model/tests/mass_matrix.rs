//! M(q) of Appendix A: positive definiteness with the default armature along Table 4.1, the
//! literal published model's failure at the Table 4.1 start, the kinetic energy of an
//! independent mechanical reconstruction, and the analytic ∂M/∂q against finite differences.

mod common;

use cft_model::parameters::{D, D6, GRAVITY, L4, L5, L6};
use cft_model::{
    DynamicsError, Mat4, Parameters, Robot, SineTrajectory, Trig, Vec4, forward_dynamics, gravity,
    mass_matrix, mass_matrix_partials, potential_energy, smallest_eigenvalue,
};
use common::Rng;

/// The margin the default armature is documented to give (kg·m², rotational block).
const MARGIN: f64 = 0.05;
/// Half-width of the neighbourhood box on q2, q4, q5 [rad] (tracking errors of tenths of rad).
const BOX: f64 = 0.2;

#[test]
fn mass_matrix_is_symmetric_positive_definite_along_table_4_1_path() {
    let traj = SineTrajectory::table_4_1();
    let n = 4000;
    let path: Vec<Vec4> = (0..=n)
        .map(|k| traj.joint(traj.period() * k as f64 / n as f64).expect("reachable").q)
        .collect();
    let offsets = [-BOX, -0.5 * BOX, 0.0, 0.5 * BOX, BOX];
    let mut rng = Rng::new(7);
    for robot in [Robot::One, Robot::Two] {
        let p = Parameters::table_b1(robot);
        let published = Parameters::published(robot);
        let mut on_path = (f64::INFINITY, Vec4::zeros());
        let mut near_path = (f64::INFINITY, Vec4::zeros());
        let mut published_on_path = f64::INFINITY;
        let check = |q: Vec4, best: &mut (f64, Vec4)| {
            let m = mass_matrix(&p, &Trig::new(&q));
            assert_eq!(m, m.transpose(), "M not symmetric at {q:?}");
            let e = smallest_eigenvalue(&m);
            if e < best.0 {
                *best = (e, q);
            }
        };
        for q in &path {
            check(*q, &mut on_path);
            published_on_path =
                published_on_path.min(smallest_eigenvalue(&mass_matrix(&published, &Trig::new(q))));
        }
        for q in path.iter().step_by(12) {
            for d2 in offsets {
                for d4 in offsets {
                    for d5 in offsets {
                        check(q + Vec4::new(rng.uniform(-0.05, 0.05), d2, d4, d5), &mut near_path);
                    }
                }
            }
            // and a few interior points of the box
            for _ in 0..10 {
                check(q + rng.vec4([0.05, BOX, BOX, BOX]), &mut near_path);
            }
        }
        println!(
            "{robot:?} (armature {:?}): smallest eigenvalue of M on the Table 4.1 path {:+.4} at q = {:.3?}; \
             path ± {BOX} rad box {:+.4} at q = {:.3?}; armature zero on the path {:+.4}",
            p.armature,
            on_path.0,
            on_path.1.as_slice(),
            near_path.0,
            near_path.1.as_slice(),
            published_on_path
        );
        assert!(on_path.0 >= MARGIN, "{robot:?}: {on_path:?}");
        assert!(near_path.0 >= MARGIN, "{robot:?}: {near_path:?}");
    }
}

#[test]
fn published_robot_2_at_table_4_1_start_reports_not_positive_definite() {
    let q = SineTrajectory::table_4_1().joint(0.0).unwrap().q;
    let p = Parameters::published(Robot::Two);
    let tau = gravity(&p, &Trig::new(&q));
    let err = forward_dynamics(&p, &q, &Vec4::zeros(), &tau).unwrap_err();
    println!("published robot 2 at the Table 4.1 start: {err}");
    match err {
        DynamicsError::NotPositiveDefinite { min_eigenvalue, q: at } => {
            assert!(min_eigenvalue < 0.0 && min_eigenvalue.is_finite());
            assert_eq!(at, [q[0], q[1], q[2], q[3]]);
        }
        other => panic!("expected NotPositiveDefinite, got {other:?}"),
    }
    // The same state with the default armature is fine, and robot 1's literal model too.
    let with_armature = Parameters::table_b1(Robot::Two);
    assert!(forward_dynamics(&with_armature, &q, &Vec4::zeros(), &tau).is_ok());
    let robot1 = Parameters::published(Robot::One);
    let tau1 = gravity(&robot1, &Trig::new(&q));
    assert!(forward_dynamics(&robot1, &q, &Vec4::zeros(), &tau1).is_ok());
}

#[test]
fn armature_adds_to_the_diagonal_only() {
    let mut rng = Rng::new(3);
    for robot in [Robot::One, Robot::Two] {
        let with = Parameters::table_b1(robot);
        let without = Parameters::published(robot);
        for _ in 0..50 {
            let t = Trig::new(&rng.vec4([1.0, 3.0, 3.0, 3.0]));
            let diff = mass_matrix(&with, &t) - mass_matrix(&without, &t);
            let expected = Mat4::from_diagonal(&Vec4::from(with.armature));
            assert!((diff - expected).abs().max() < 1e-13, "{diff}");
        }
    }
}

/// Forward-mode dual number a + b ε (ε² = 0): exact first derivatives for the reconstruction.
#[derive(Clone, Copy, Debug)]
struct Dual {
    v: f64,
    d: f64,
}

impl Dual {
    fn c(v: f64) -> Self {
        Dual { v, d: 0.0 }
    }
    fn sin(self) -> Self {
        Dual { v: self.v.sin(), d: self.d * self.v.cos() }
    }
    fn cos(self) -> Self {
        Dual { v: self.v.cos(), d: -self.d * self.v.sin() }
    }
}

impl std::ops::Add for Dual {
    type Output = Dual;
    fn add(self, o: Dual) -> Dual {
        Dual { v: self.v + o.v, d: self.d + o.d }
    }
}
impl std::ops::Sub for Dual {
    type Output = Dual;
    fn sub(self, o: Dual) -> Dual {
        Dual { v: self.v - o.v, d: self.d - o.d }
    }
}
impl std::ops::Mul for Dual {
    type Output = Dual;
    fn mul(self, o: Dual) -> Dual {
        Dual { v: self.v * o.v, d: self.d * o.v + self.v * o.d }
    }
}
impl std::ops::Mul<f64> for Dual {
    type Output = Dual;
    fn mul(self, k: f64) -> Dual {
        Dual { v: self.v * k, d: self.d * k }
    }
}

/// A point in the arm frame: u radial (from the q2 axis), v out of the arm plane, z up.
type Arm = [Dual; 3];
/// A point in the world frame.
type World = [Dual; 3];

/// World position of arm-frame point `p` for base translation q1 and rotation q2.
fn to_world(q1: Dual, q2: Dual, p: Arm) -> World {
    let (s2, c2) = (q2.sin(), q2.cos());
    [q1 + p[0] * c2 - p[1] * s2, p[0] * s2 + p[1] * c2, p[2]]
}

/// World direction (no translation) of arm-frame vector `p`.
fn dir_world(q2: Dual, p: Arm) -> World {
    let (s2, c2) = (q2.sin(), q2.cos());
    [p[0] * c2 - p[1] * s2, p[0] * s2 + p[1] * c2, p[2]]
}

fn vel_dot(a: &World, b: &World) -> f64 {
    a[0].d * b[0].d + a[1].d * b[1].d + a[2].d * b[2].d
}

/// In-plane unit vector of a link at angle φ: radial −sin φ, height cos φ.
fn e(phi: Dual) -> (Dual, Dual) {
    (Dual::c(0.0) - phi.sin(), phi.cos())
}
/// Its derivative direction: radial −cos φ, height −sin φ.
fn f(phi: Dual) -> (Dual, Dual) {
    (Dual::c(0.0) - phi.cos(), Dual::c(0.0) - phi.sin())
}

/// Kinetic energy of the reconstruction and its potential energy (heights of the point masses
/// and first moments), at q with velocity qd, from the mechanism geometry alone.
fn reconstruction(p: &Parameters, q: &Vec4, qd: &Vec4) -> (f64, f64) {
    let th = |i: usize| p.theta[i - 1];
    let x = |i: usize| Dual { v: q[i], d: qd[i] };
    let (q1, q2, a, b) = (x(0), x(1), x(2), x(3));
    let ab = a + b;
    // Slider of eq. 2.1 on the horizontal through the link-4 pivot, then links 4, 5, 6.
    let q3 = Dual::c(D) + (ab.sin() + a.sin()) * L4;
    let o4 = (q3, Dual::c(0.0));
    let o5 = (o4.0 + e(a).0 * L4, o4.1 + e(a).1 * L4);
    let p11 = (o5.0 + e(ab).0 * L5, o5.1 + e(ab).1 * L5);
    let p12 = (p11.0 + e(a).0 * L6, p11.1 + e(a).1 * L6);
    let v_off = Dual::c(-D6);
    let zero = Dual::c(0.0);

    let point = |m: f64, uz: (Dual, Dual), v: Dual| {
        let r = to_world(q1, q2, [uz.0, v, uz.1]);
        0.5 * m * vel_dot(&r, &r)
    };
    // A massless first moment h = tx e(φ) + ty f(φ) on a body with origin o: KE term ȯ·ḣ.
    let first_moment = |o: (Dual, Dual), v: Dual, phi: Dual, tx: f64, ty: f64| {
        let ro = to_world(q1, q2, [o.0, v, o.1]);
        let h = (e(phi).0 * tx + f(phi).0 * ty, e(phi).1 * tx + f(phi).1 * ty);
        let rh = dir_world(q2, [h.0, zero, h.1]);
        (vel_dot(&ro, &rh), h.1.v)
    };
    let base_origin = to_world(q1, q2, [zero, zero, zero]);
    let base_moment = dir_world(q2, [Dual::c(th(3)), Dual::c(-th(2)), zero]);

    let (k4, z4) = first_moment(o4, zero, a, th(5), th(6));
    let (k5, z5) = first_moment(o5, zero, ab, th(9), th(10));
    let (k6, z6) = first_moment(p11, v_off, a, th(7), th(8));
    let kinetic = 0.5 * th(1) * qd[0] * qd[0]
        + 0.5 * th(4) * qd[1] * qd[1]
        + vel_dot(&base_origin, &base_moment)
        + point(th(11), p11, v_off)
        + point(th(12), p12, zero)
        + k4
        + k5
        + k6;
    let potential = GRAVITY * (th(11) * p11.1.v + th(12) * p12.1.v + z4 + z5 + z6);
    (kinetic, potential)
}

#[test]
fn mass_matrix_is_kinetic_energy_of_the_mechanism_reconstruction() {
    let mut rng = Rng::new(11);
    let mut worst: f64 = 0.0;
    for _ in 0..2000 {
        let p = common::random_inertial_parameters(&mut rng);
        let q = rng.vec4([1.0, 3.2, 3.2, 3.2]);
        let qd = rng.vec4([1.0, 2.0, 2.0, 2.0]);
        let m = mass_matrix(&p, &Trig::new(&q));
        let k_model = 0.5 * qd.dot(&(m * qd));
        let (k_recon, p_recon) = reconstruction(&p, &q, &qd);
        // scale: the kinetic energy with |M| entries, immune to cancellation
        let scale = 0.5 * qd.abs().dot(&(m.abs() * qd.abs()));
        let rel = (k_model - k_recon).abs() / scale;
        worst = worst.max(rel);
        assert!(rel < 1e-12, "KE {k_model} vs reconstruction {k_recon} at q = {q:?}");
        let p_model = potential_energy(&p, &q);
        assert!(
            (p_model - p_recon).abs() < 1e-12 * (1.0 + p_model.abs()),
            "P {p_model} vs {p_recon}"
        );
    }
    println!("largest relative difference ½q̇ᵀMq̇ vs reconstruction: {worst:.2e}");
}

#[test]
fn mass_matrix_partials_match_central_differences() {
    let mut rng = Rng::new(5);
    let h = 1e-6;
    let mut worst: f64 = 0.0;
    for _ in 0..300 {
        let p = common::random_inertial_parameters(&mut rng);
        let q = rng.vec4([1.0, 3.2, 3.2, 3.2]);
        let dm = mass_matrix_partials(&p, &Trig::new(&q));
        for (i, dmi) in dm.iter().enumerate() {
            let mut step = Vec4::zeros();
            step[i] = h;
            let fd = (mass_matrix(&p, &Trig::new(&(q + step)))
                - mass_matrix(&p, &Trig::new(&(q - step))))
                / (2.0 * h);
            let err = (dmi - fd).abs().max();
            let scale = mass_matrix(&p, &Trig::new(&q)).abs().max();
            worst = worst.max(err / scale);
            assert!(err <= 1e-8 * scale, "∂M/∂q[{i}] at {q:?}: analytic {dmi} vs fd {fd}");
        }
    }
    println!("largest |∂M/∂q − central difference| / |M|: {worst:.2e}");
}
