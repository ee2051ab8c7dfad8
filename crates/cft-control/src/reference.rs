//! Reference trajectory and errors, eqs. 3.2–3.5 and 4.6, for any number of neighbours,
//! and the three coupling schemes of §3.1.
//!
//! Notation: q_i is the own measured position, S = Σ_j q_j the sum of the n neighbours'
//! measured positions (the controller's input), and
//!
//! ```text
//! e_ii   = q_i − q_d                                   (3.4.a)
//! e_sync = Σ_j e_ij = Σ_j (q_i − q_j) = n q_i − S      (3.5.a summed over j, as in 4.6)
//! ```
//!
//! with the same for the estimated derivatives (Σ_j (q̇_i − q̇_j) = n q̇_i − Ṡ, the
//! estimators being linear, see [`crate::velocity`]).
//!
//! [`Coupling`]:
//! - `Mutual` (§3.3, eqs. 3.2, 4.6): q_r = q_d − k e_sync, q̇_r = q̇_d − k ė_sync,
//!   q̈_r = q̈_d − k ë_sync, so s = q_i − q_r = e_ii + k Σ_j e_ij (3.3.a, 4.6). With two
//!   robots this is the report's q_ri = q_d − k(q_i − q_j).
//! - `Leader` (§3.1): the leader tracks q_d and ignores the others: q_r = q_d (k = 0
//!   whatever the schedule says); there is no communication towards the leader.
//! - `Follower` (§3.1, "the goal for the follower is to follow a trajectory based on the
//!   actual states of the leader robot"; Rademakers 2003, external/leader–follower
//!   synchronization): the follower's reference is the leader's measured state,
//!   q_r = S/n, q̇_r = Ṡ/n, q̈_r = S̈/n (with n = 1 the leader's position and its estimated
//!   derivatives; with several leaders their mean), so s = q_i − q_leader. k is not used.
//!   With no neighbour (n = 0) the follower falls back to q_r = q_d.
//!
//! e_ii and e_sync are reported for every scheme (they feed the error indices of eq. 4.7).

use cft_model::Vec4;
use cft_model::trajectory::SineTrajectory;

use crate::velocity::Estimate;

/// The synchronization scheme (§3.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Coupling {
    /// Mutual (cooperative) synchronization, eqs. 3.2 and 4.6.
    #[default]
    Mutual,
    /// Leader of a leader–follower pair: tracks q_d, ignores the neighbours.
    Leader,
    /// Follower: tracks the leader's measured position and estimated derivatives.
    Follower,
}

/// The desired trajectory q_d and its exact derivatives at one instant (Table 4.1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Desired {
    pub q: Vec4,
    pub qd: Vec4,
    pub qdd: Vec4,
}

/// q_d(t), q̇_d(t), q̈_d(t) of `trajectory`. Where the inverse kinematics fails (the
/// trajectory leaves the workspace; [`crate::Config::validate`] rejects trajectories that do
/// so within a period) the sample is NaN, and so is every torque computed from it.
pub fn desired_at(trajectory: &SineTrajectory, t: f64) -> Desired {
    match trajectory.joint(t) {
        Ok(j) => Desired { q: j.q, qd: j.qd, qdd: j.qdd },
        Err(_) => Desired {
            q: Vec4::repeat(f64::NAN),
            qd: Vec4::repeat(f64::NAN),
            qdd: Vec4::repeat(f64::NAN),
        },
    }
}

/// The reference q_r and its derivatives, and the errors built from it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reference {
    /// q_r (3.2.a).
    pub q: Vec4,
    /// q̇_r (3.2.b).
    pub qd: Vec4,
    /// q̈_r (3.2.c).
    pub qdd: Vec4,
    /// s = q_i − q_r (3.3.a).
    pub s: Vec4,
    /// ṡ = q̇_i − q̇_r (3.3.b).
    pub sd: Vec4,
    /// e_ii = q_i − q_d (3.4.a).
    pub e: Vec4,
    /// e_sync = Σ_j (q_i − q_j) = n q_i − S (3.5.a).
    pub e_sync: Vec4,
}

/// What robot i knows at a sample: measurements and their estimated derivatives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measured {
    /// The own measured position q_i.
    pub q: Vec4,
    /// The estimate of q_i and its derivatives.
    pub own: Estimate,
    /// The number n of neighbours.
    pub n: u32,
    /// The measured sum S = Σ_j q_j of the neighbours' positions.
    pub sum: Vec4,
    /// The estimate of S and its derivatives.
    pub neighbours: Estimate,
}

/// The reference and the errors of robot i for the weight `k`.
pub fn reference(coupling: Coupling, k: f64, desired: &Desired, m: &Measured) -> Reference {
    let Measured { q, own, n, sum, neighbours } = m;
    let n = *n;
    let nf = f64::from(n);
    let e_sync = q * nf - sum;
    let (q_r, qd_r, qdd_r) = match coupling {
        Coupling::Mutual => {
            let ed_sync = own.vel * nf - neighbours.vel;
            let edd_sync = own.acc * nf - neighbours.acc;
            (desired.q - e_sync * k, desired.qd - ed_sync * k, desired.qdd - edd_sync * k)
        }
        Coupling::Leader => (desired.q, desired.qd, desired.qdd),
        Coupling::Follower if n > 0 => (sum / nf, neighbours.vel / nf, neighbours.acc / nf),
        Coupling::Follower => (desired.q, desired.qd, desired.qdd),
    };
    Reference {
        q: q_r,
        qd: qd_r,
        qdd: qdd_r,
        s: q - q_r,
        sd: own.vel - qd_r,
        e: q - desired.q,
        e_sync,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn est(pos: Vec4, vel: Vec4, acc: Vec4) -> Estimate {
        Estimate { pos, vel, acc }
    }

    fn measured(q: Vec4, own: Estimate, n: u32, sum: Vec4, neighbours: Estimate) -> Measured {
        Measured { q, own, n, sum, neighbours }
    }

    fn desired() -> Desired {
        Desired {
            q: Vec4::new(0.1, 0.2, 2.4, -0.3),
            qd: Vec4::new(0.01, 0.02, 0.03, 0.04),
            qdd: Vec4::new(-0.1, -0.2, -0.3, -0.4),
        }
    }

    #[test]
    fn mutual_reference_of_two_robots_is_eq_3_2_by_hand() {
        let d = desired();
        let qi = Vec4::new(0.11, 0.19, 2.41, -0.29);
        let qj = Vec4::new(0.09, 0.22, 2.38, -0.31);
        let vi = Vec4::new(0.02, 0.01, 0.0, 0.05);
        let vj = Vec4::new(0.0, 0.03, 0.04, 0.02);
        let ai = Vec4::new(1.0, 2.0, 3.0, 4.0);
        let aj = Vec4::new(0.5, 0.5, 0.5, 0.5);
        let k = 0.3;
        let m = measured(qi, est(qi, vi, ai), 1, qj, est(qj, vj, aj));
        let r = reference(Coupling::Mutual, k, &d, &m);
        for j in 0..4 {
            let q_r = d.q[j] - k * (qi[j] - qj[j]);
            let qd_r = d.qd[j] - k * (vi[j] - vj[j]);
            let qdd_r = d.qdd[j] - k * (ai[j] - aj[j]);
            assert!((r.q[j] - q_r).abs() < 1e-15);
            assert!((r.qd[j] - qd_r).abs() < 1e-15);
            assert!((r.qdd[j] - qdd_r).abs() < 1e-15);
            // 3.3.a: s = e_ii + k e_ij; 3.3.b likewise.
            let s = (qi[j] - d.q[j]) + k * (qi[j] - qj[j]);
            let sd = (vi[j] - d.qd[j]) + k * (vi[j] - vj[j]);
            assert!((r.s[j] - s).abs() < 1e-15);
            assert!((r.sd[j] - sd).abs() < 1e-15);
            assert!((r.e[j] - (qi[j] - d.q[j])).abs() < 1e-15);
            assert!((r.e_sync[j] - (qi[j] - qj[j])).abs() < 1e-15);
        }
    }

    #[test]
    fn mutual_reference_sums_the_errors_to_every_neighbour_eq_4_6() {
        let d = desired();
        let qi = Vec4::new(0.11, 0.19, 2.41, -0.29);
        let others = [
            Vec4::new(0.09, 0.22, 2.38, -0.31),
            Vec4::new(0.12, 0.18, 2.44, -0.25),
            Vec4::new(0.10, 0.21, 2.40, -0.30),
        ];
        let sum: Vec4 = others.iter().sum();
        let k = 0.2;
        let zero = Vec4::zeros();
        let m = measured(qi, est(qi, zero, zero), 3, sum, est(sum, zero, zero));
        let r = reference(Coupling::Mutual, k, &d, &m);
        let e_sync: Vec4 = others.iter().map(|qj| qi - qj).sum();
        assert!((r.e_sync - e_sync).norm() < 1e-15);
        assert!((r.s - ((qi - d.q) + e_sync * k)).norm() < 1e-15);
    }

    #[test]
    fn leader_ignores_neighbours_and_follower_tracks_the_leader_state() {
        let d = desired();
        let qi = Vec4::new(0.11, 0.19, 2.41, -0.29);
        let ql = Vec4::new(0.09, 0.22, 2.38, -0.31);
        let vl = Vec4::new(0.0, 0.03, 0.04, 0.02);
        let al = Vec4::new(0.5, 0.6, 0.7, 0.8);
        let own = est(qi, Vec4::repeat(0.01), Vec4::repeat(0.1));
        let m = measured(qi, own, 1, ql, est(ql, vl, al));
        let leader = reference(Coupling::Leader, 0.5, &d, &m);
        assert_eq!((leader.q, leader.qd, leader.qdd), (d.q, d.qd, d.qdd));
        let follower = reference(Coupling::Follower, 0.5, &d, &m);
        assert_eq!((follower.q, follower.qd, follower.qdd), (ql, vl, al));
        assert!((follower.s - (qi - ql)).norm() < 1e-15);
        assert!((follower.e - (qi - d.q)).norm() < 1e-15);
        // Without a leader the follower tracks q_d.
        let m0 = measured(qi, own, 0, Vec4::zeros(), own);
        let alone = reference(Coupling::Follower, 0.5, &d, &m0);
        assert_eq!(alone.q, d.q);
    }
}
