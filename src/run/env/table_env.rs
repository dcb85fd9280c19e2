//! The one [`Environment`] impl of the environments that are their compiled `Tables`
//! (FrozenLake, CliffWalking, Taxi, Blackjack, the declared and random MDPs, the
//! bandit): such an environment implements `TableEnv` (its tables, its number of
//! actions, and its drawing, panels or names when it has them), and the blanket impl here
//! delegates the rest to the tables, so the environment's file holds only how its
//! tables are built. `step` is the tables' own, inlined into each monomorphised learner.

use crate::run::env::panels::Panels;
use crate::run::env::tables::Tables;
use crate::run::env::{Environment, Layout, Model, Names, Step};
use crate::run::rng::RunRng;

/// An environment that is its `Tables`: everything [`Environment`] asks is read from
/// them (states, actions, terminal states, start distribution, steps, exact model).
pub(crate) trait TableEnv: Send + Sync {
    /// `Some(k)`: every state has the same `k` actions, a constant after
    /// monomorphisation (the learners' row slices have a fixed length); `None`: each
    /// state has its own count, read from the tables.
    const ACTIONS: Option<usize>;
    /// The compiled tables.
    fn tables(&self) -> &Tables;
    /// The grid drawing ([`Environment::layout`]), for the gridworlds.
    fn drawing(&self) -> Option<Layout> {
        None
    }
    /// The drawing as panels ([`Environment::panels`]), for Taxi and Blackjack.
    fn panel_drawing(&self) -> Option<Panels> {
        None
    }
    /// The declared names of states and actions ([`Environment::names`]).
    fn declared_names(&self) -> Names {
        Names::default()
    }
}

impl<T: TableEnv> Environment for T {
    fn n_states(&self) -> usize {
        self.tables().actions.len()
    }
    #[inline(always)]
    fn n_actions(&self) -> usize {
        match T::ACTIONS {
            Some(k) => k,
            None => self.tables().n_actions,
        }
    }
    #[inline(always)]
    fn actions(&self, s: usize) -> usize {
        match T::ACTIONS {
            Some(k) => k,
            None => self.tables().actions[s],
        }
    }
    #[inline]
    fn reset(&self, rng: &mut RunRng) -> usize {
        self.tables().reset(rng)
    }
    fn starts(&self) -> Vec<(usize, f64)> {
        self.tables().starts()
    }
    #[inline(always)]
    fn step(&self, s: usize, a: usize, rng: &mut RunRng) -> Step {
        self.tables().step(s, a, rng)
    }
    #[inline]
    fn is_terminal(&self, s: usize) -> bool {
        self.tables().terminal[s]
    }
    fn model(&self) -> Model {
        self.tables().model()
    }
    fn layout(&self) -> Option<Layout> {
        self.drawing()
    }
    fn panels(&self) -> Option<Panels> {
        self.panel_drawing()
    }
    fn names(&self) -> Names {
        self.declared_names()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::env::tables::RewardDist;

    /// Two states with two and one actions; the second is terminal.
    struct Two(Tables);
    impl TableEnv for Two {
        const ACTIONS: Option<usize> = None;
        fn tables(&self) -> &Tables {
            &self.0
        }
    }

    /// The same tables, every state declared with two actions.
    struct Even(Tables);
    impl TableEnv for Even {
        const ACTIONS: Option<usize> = Some(2);
        fn tables(&self) -> &Tables {
            &self.0
        }
    }

    fn tables() -> Tables {
        let mut t = Tables::new(vec![2, 1], vec![false, true]);
        t.push([
            (0, 0.5, RewardDist::Fixed(-1.0)),
            (1, 0.5, RewardDist::Fixed(2.0)),
        ]);
        t.push([(1, 1.0, RewardDist::Fixed(3.0))]);
        t.push([]);
        t.push([]);
        t.set_starts(vec![(0, 1.0)]);
        t
    }

    #[test]
    fn the_blanket_impl_reads_the_tables() {
        let env = Two(tables());
        assert_eq!((env.n_states(), env.n_actions()), (2, 2));
        assert_eq!((env.actions(0), env.actions(1)), (2, 1));
        assert_eq!(Even(tables()).actions(1), 2);
        let mut rng = RunRng::seed_from_u64(1);
        assert_eq!(env.reset(&mut rng), 0);
        assert_eq!(env.starts(), vec![(0, 1.0)]);
        assert!(env.is_terminal(1) && !env.is_terminal(0));
        let st = env.step(0, 1, &mut rng);
        assert_eq!((st.next, st.reward, st.terminal), (1, 3.0, true));
        // The model and the sampler agree: action 0 ends half the time, with reward 2.
        assert_eq!(env.model().outcomes(0, 0).len(), 2);
        let ends = (0..10_000)
            .filter(|_| env.step(0, 0, &mut rng).terminal)
            .count();
        assert!((4_700..5_300).contains(&ends), "{ends}");
        assert!(env.layout().is_none() && env.names() == Names::default());
    }
}
