//! Contact episodes of a plant with contacts (rapier): a pair of bodies that touches over
//! consecutive ticks is one episode, reported once when it ends with its time span and its
//! largest penetration and impulse.

use kairos_contract::{Contact, ContactBody};
use std::collections::BTreeMap;

/// One pair's contact over consecutive ticks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Episode {
    /// The pair, `a < b`.
    pub a: ContactBody,
    /// The second body.
    pub b: ContactBody,
    /// First tick time with the contact \[s\].
    pub start: f64,
    /// Last tick time with the contact \[s\].
    pub end: f64,
    /// Largest penetration depth \[m\].
    pub penetration: f64,
    /// Largest impulse in one step [N·s].
    pub impulse: f64,
}

/// The episodes still open.
#[derive(Debug, Clone, Default)]
pub struct Episodes {
    open: BTreeMap<(ContactBody, ContactBody), Episode>,
}

impl Episodes {
    /// Takes the contacts of the step that ended at `t`; returns the episodes that ended
    /// before it (their pair did not touch in this step), in pair order.
    pub fn update(&mut self, t: f64, contacts: &[Contact]) -> Vec<Episode> {
        for c in contacts {
            let e = self.open.entry((c.a, c.b)).or_insert(Episode {
                a: c.a,
                b: c.b,
                start: t,
                end: t,
                penetration: 0.0,
                impulse: 0.0,
            });
            e.end = t;
            e.penetration = e.penetration.max(c.penetration);
            e.impulse = e.impulse.max(c.impulse);
        }
        let ended: Vec<_> = self
            .open
            .iter()
            .filter(|(_, e)| e.end < t)
            .map(|(k, e)| (*k, *e))
            .collect();
        for (k, _) in &ended {
            self.open.remove(k);
        }
        ended.into_iter().map(|(_, e)| e).collect()
    }

    /// Ends every open episode (the run ended).
    pub fn close(&mut self) -> Vec<Episode> {
        std::mem::take(&mut self.open).into_values().collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn touch(arm: usize, pen: f64, imp: f64) -> Contact {
        Contact {
            a: ContactBody::Link { arm, link: 2 },
            b: ContactBody::Obstacle(0),
            penetration: pen,
            impulse: imp,
        }
    }

    #[test]
    fn a_contact_over_consecutive_ticks_is_one_episode_with_its_peaks() {
        let mut e = Episodes::default();
        assert!(e.update(0.0, &[touch(0, 0.001, 0.5)]).is_empty());
        assert!(e.update(0.001, &[touch(0, 0.003, 0.2)]).is_empty());
        let ended = e.update(0.002, &[touch(1, 0.0, 0.1)]);
        assert_eq!(ended.len(), 1);
        let ep = ended[0];
        assert_eq!((ep.start, ep.end), (0.0, 0.001));
        assert_eq!((ep.penetration, ep.impulse), (0.003, 0.5));
        let rest = e.close();
        assert_eq!(rest.len(), 1);
        assert_eq!(rest[0].a, ContactBody::Link { arm: 1, link: 2 });
    }
}
