//! Who sees whom: the neighbours N_i of robot i in eq. 4.6, where controller i couples to
//! Σ_{j ∈ N_i} (q_i − q_j). The master gives controller i the mean of its neighbours'
//! positions as `q_other` and their number as `n_neighbours` (the controller takes
//! Σ_j q_j = n · q_other).
//!
//! For the report's two robots the ring, all-to-all and the chain are the same: each robot
//! sees the other.

/// The coupling graph of N robots (robots are 0-based here, 1-based in scenario files).
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Topology {
    /// Robot i sees i − 1 and i + 1 (mod N).
    Ring,
    /// Every robot sees every other robot.
    AllToAll,
    /// Robot i sees i − 1 and i + 1 where they exist (the ends see one robot).
    Chain,
    /// The leader sees nobody (`n_neighbours` = 0: it only tracks its trajectory); every
    /// other robot sees only the leader.
    LeaderFollowers { leader: usize },
    /// Robot i sees the robots listed in `neighbours[i]`.
    Explicit(Vec<Vec<usize>>),
}

impl Topology {
    /// The names a scenario file uses for the topology (not for an explicit list).
    pub const NAMES: [&'static str; 4] = ["ring", "all-to-all", "chain", "leader-followers"];

    /// The topology named `name` (one of [`Topology::NAMES`]); `leader` (0-based) is used by
    /// leader-followers only.
    pub fn from_name(name: &str, leader: usize) -> Option<Topology> {
        Some(match name {
            "ring" => Topology::Ring,
            "all-to-all" => Topology::AllToAll,
            "chain" => Topology::Chain,
            "leader-followers" => Topology::LeaderFollowers { leader },
            _ => return None,
        })
    }

    /// The neighbours of robot `i` of `n` (sorted, without `i`, without repeats).
    pub fn neighbours(&self, n: usize, i: usize) -> Vec<usize> {
        let mut v: Vec<usize> = match self {
            Topology::Ring if n > 1 => vec![(i + n - 1) % n, (i + 1) % n],
            Topology::Ring => vec![],
            Topology::AllToAll => (0..n).collect(),
            Topology::Chain => [i.checked_sub(1), Some(i + 1)].into_iter().flatten().collect(),
            Topology::LeaderFollowers { leader } if i == *leader => vec![],
            Topology::LeaderFollowers { leader } => vec![*leader],
            Topology::Explicit(list) => list.get(i).cloned().unwrap_or_default(),
        };
        v.retain(|&j| j != i && j < n);
        v.sort_unstable();
        v.dedup();
        v
    }

    /// A short name for tables ("ring", "leader-followers (leader 1)", "explicit").
    pub fn name(&self) -> String {
        match self {
            Topology::Ring => "ring".into(),
            Topology::AllToAll => "all-to-all".into(),
            Topology::Chain => "chain".into(),
            Topology::LeaderFollowers { leader } => {
                format!("leader-followers (leader {})", leader + 1)
            }
            Topology::Explicit(_) => "explicit".into(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ring_and_all_to_all_neighbours_exclude_self_and_have_the_expected_count() {
        for n in 2..=9 {
            for i in 0..n {
                let ring = Topology::Ring.neighbours(n, i);
                let all = Topology::AllToAll.neighbours(n, i);
                assert!(!ring.contains(&i) && !all.contains(&i));
                assert_eq!(ring.len(), if n == 2 { 1 } else { 2 }, "ring of {n}");
                assert_eq!(all.len(), n - 1);
                assert!(ring.iter().all(|j| all.contains(j)));
            }
        }
    }

    #[test]
    fn two_robots_see_each_other_in_every_topology_but_leader_followers() {
        for name in Topology::NAMES {
            let t = Topology::from_name(name, 0).unwrap();
            if name == "leader-followers" {
                assert_eq!(t.neighbours(2, 0), Vec::<usize>::new(), "the leader sees nobody");
            } else {
                assert_eq!(t.neighbours(2, 0), vec![1], "{name}");
            }
            assert_eq!(t.neighbours(2, 1), vec![0], "{name}");
        }
    }

    #[test]
    fn a_chain_has_two_ends_with_one_neighbour() {
        let c = Topology::Chain;
        assert_eq!(c.neighbours(5, 0), vec![1]);
        assert_eq!(c.neighbours(5, 2), vec![1, 3]);
        assert_eq!(c.neighbours(5, 4), vec![3]);
    }

    #[test]
    fn followers_see_only_the_leader() {
        let t = Topology::LeaderFollowers { leader: 2 };
        assert!(t.neighbours(4, 2).is_empty());
        for i in [0, 1, 3] {
            assert_eq!(t.neighbours(4, i), vec![2]);
        }
    }
}
