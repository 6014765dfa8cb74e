//! Which task an agent model's slots stand for, and the features that describe them: the tag
//! game's "it" among the agents, or a ball game's holder or team in possession. A model file
//! names its catalog ([`AgentCatalog`]); the feature server computes that catalog's bits
//! ([`CatalogExtractor`]), and the classifier turns the model's slots back into labels
//! ([`AgentCatalog::label_of_slot`]). Training and the live pipeline go through the same
//! functions.
//!
//! All three share the agent model's layout (22 unary, 9 switch and 5 staying bits, weights
//! tied across the slots), so one trainer and one set of decoders serve them.

use serde::{Deserialize, Serialize};

use crate::agent::{self, AgentExtractor, AgentFeatures};
use crate::ball::holder_task::{self, HolderTaskExtractor};
use crate::ball::team_task::{self, TeamTaskExtractor};
use crate::space::plan::PlanExtractor;
use seeker_frames::{AgentMasks, FeatureFrame, LABEL_NONE, LABEL_UNKNOWN, MAX_AGENTS, TrackFrame};

/// The task of an agent model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AgentCatalog {
    /// The tag game's "it" ([`agent`]): slot i is the frame's agent i, and some agent always
    /// holds the role.
    #[default]
    Tag,
    /// A ball game's team in possession ([`team_task`]): slots 0 and 1 are the frames' teams
    /// 0 and 1 (the classes of an import whose `--classes` name its teams: home, away),
    /// slot 2 is nobody. Team 0 attacks +x.
    Team,
    /// A ball game's holder ([`holder_task`]): slot 0 is nobody, slot s + 1 the frame's
    /// agent s.
    Holder,
}

/// Team k is class k: the team task's classes are the frames' own team indices.
const TEAMS_AS_CLASSES: [u8; 2] = [0, 1];

impl AgentCatalog {
    pub const ALL: [AgentCatalog; 3] =
        [AgentCatalog::Tag, AgentCatalog::Team, AgentCatalog::Holder];

    pub fn name(self) -> &'static str {
        match self {
            AgentCatalog::Tag => "tag",
            AgentCatalog::Team => "team",
            AgentCatalog::Holder => "holder",
        }
    }

    /// The names of its unary, switch and staying bits.
    pub fn names(
        self,
    ) -> (
        &'static [&'static str],
        &'static [&'static str],
        &'static [&'static str],
    ) {
        match self {
            AgentCatalog::Tag => (&agent::UNARY_NAMES, &agent::PAIR_NAMES, &agent::STAY_NAMES),
            AgentCatalog::Team => (
                &team_task::UNARY_NAMES,
                &team_task::PAIR_NAMES,
                &team_task::STAY_NAMES,
            ),
            AgentCatalog::Holder => (
                &holder_task::UNARY_NAMES,
                &holder_task::PAIR_NAMES,
                &holder_task::STAY_NAMES,
            ),
        }
    }

    /// The catalog's identity, carried by every feature frame: a model of another catalog is
    /// refused. The tag catalog's is [`agent::fingerprint`] (the models saved before the
    /// others existed carry it); the ball catalogs' hash their name and their bits' names,
    /// which spell their thresholds.
    pub fn fingerprint(self) -> u64 {
        // Every feature frame carries it: worked out once.
        static BALL: std::sync::OnceLock<[u64; 2]> = std::sync::OnceLock::new();
        let ball =
            || *BALL.get_or_init(|| [AgentCatalog::Team, AgentCatalog::Holder].map(Self::hash));
        match self {
            AgentCatalog::Tag => agent::fingerprint(),
            AgentCatalog::Team => ball()[0],
            AgentCatalog::Holder => ball()[1],
        }
    }

    /// FNV-1a over a ball catalog's name and its bits' names.
    fn hash(self) -> u64 {
        match self {
            AgentCatalog::Tag => agent::fingerprint(),
            other => {
                let mut h: u64 = 0xcbf2_9ce4_8422_2325;
                let (u, p, s) = other.names();
                for name in std::iter::once(&other.name()).chain(u).chain(p).chain(s) {
                    // FNV-1a, with a separator so that names cannot run together.
                    for &b in name.as_bytes().iter().chain(&[0]) {
                        h ^= u64::from(b);
                        h = h.wrapping_mul(0x0000_0100_0000_01b3);
                    }
                }
                h
            }
        }
    }

    /// The catalog whose features carry `fingerprint`.
    pub fn of_fingerprint(fingerprint: u64) -> Option<Self> {
        Self::ALL
            .into_iter()
            .find(|c| c.fingerprint() == fingerprint)
    }

    /// Observation functions computed for a frame of `present` present slots: every named
    /// bit per slot, and the switch bits per ordered pair.
    pub fn functions(self, present: usize) -> usize {
        let (u, p, s) = self.names();
        present * (u.len() + s.len()) + present * present.saturating_sub(1) * p.len()
    }

    /// The model's slots for a frame of `agents` agents.
    pub fn slots(self, agents: usize) -> usize {
        match self {
            AgentCatalog::Tag => agents,
            AgentCatalog::Team => 3,
            AgentCatalog::Holder => (agents + 1).min(MAX_AGENTS),
        }
    }

    /// The slot that stands for "nobody holds the role", if the task has one.
    pub fn nobody(self) -> Option<usize> {
        match self {
            AgentCatalog::Tag => None,
            AgentCatalog::Team => Some(team_task::NOBODY),
            AgentCatalog::Holder => Some(holder_task::NOBODY),
        }
    }

    /// A frame's label as the model's slot; `None` for an unknown label, or a label the task
    /// cannot hold (none, for tag; a third class, for team).
    pub fn slot_of_label(self, label: u8) -> Option<u8> {
        match (self, label) {
            (_, LABEL_UNKNOWN) => None,
            (AgentCatalog::Tag, LABEL_NONE) => None,
            (AgentCatalog::Tag, l) => Some(l),
            (AgentCatalog::Team, LABEL_NONE) => Some(team_task::NOBODY as u8),
            (AgentCatalog::Team, l) => (l < 2).then_some(l),
            (AgentCatalog::Holder, LABEL_NONE) => Some(holder_task::NOBODY as u8),
            (AgentCatalog::Holder, l) => l.checked_add(1).filter(|&s| usize::from(s) < MAX_AGENTS),
        }
    }

    /// A slot of the model as a frame's label (an agent, a class, or [`LABEL_NONE`]).
    pub fn label_of_slot(self, slot: usize) -> u8 {
        match self {
            AgentCatalog::Tag => slot as u8,
            AgentCatalog::Team if slot == team_task::NOBODY => LABEL_NONE,
            AgentCatalog::Team => slot as u8,
            AgentCatalog::Holder if slot == holder_task::NOBODY => LABEL_NONE,
            AgentCatalog::Holder => (slot - 1) as u8,
        }
    }

    /// The model's marginals per slot as a label frame carries them: per agent (or class)
    /// into `out`, none's apart. Returns (labels written, none's marginal); allocates nothing
    /// (the classifier's per-frame path).
    pub fn write_marginals(self, slots: &[f64], out: &mut [f64]) -> (usize, f64) {
        let mut none = 0.0;
        let mut written = 0;
        for (s, &m) in slots.iter().enumerate() {
            if Some(s) == self.nobody() {
                none = m;
            } else {
                out[written] = m;
                written += 1;
            }
        }
        (written, none)
    }

    /// A fresh extractor of this catalog's features (one per stream).
    pub fn extractor(self) -> CatalogExtractor {
        match self {
            AgentCatalog::Tag => CatalogExtractor::Tag(Box::default()),
            AgentCatalog::Team => CatalogExtractor::Team(TeamTaskExtractor::default()),
            AgentCatalog::Holder => CatalogExtractor::Holder(HolderTaskExtractor::default()),
        }
    }
}

impl std::fmt::Display for AgentCatalog {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for AgentCatalog {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|c| c.name() == s)
            .ok_or_else(|| format!("expected tag, team or holder, found {s:?}"))
    }
}

/// One stream's feature state, of one catalog or of a selection from a generated space.
#[derive(Debug, Clone)]
pub enum CatalogExtractor {
    /// Boxed: its history is hundreds of bytes.
    Tag(Box<AgentExtractor>),
    Team(TeamTaskExtractor),
    Holder(HolderTaskExtractor),
    /// A model's selection: only the quantities it reads.
    Selected(Box<PlanExtractor>),
}

impl CatalogExtractor {
    pub fn catalog(&self) -> AgentCatalog {
        match self {
            CatalogExtractor::Tag(_) => AgentCatalog::Tag,
            CatalogExtractor::Team(_) => AgentCatalog::Team,
            CatalogExtractor::Holder(_) => AgentCatalog::Holder,
            CatalogExtractor::Selected(p) => p.selection().spec.task,
        }
    }

    /// The features of `frame`, which follows the frames given before.
    pub fn process(&mut self, frame: &TrackFrame) -> AgentFeatures {
        match self {
            CatalogExtractor::Tag(e) => e.process(frame),
            CatalogExtractor::Team(e) => e.process(frame, &TEAMS_AS_CLASSES),
            CatalogExtractor::Holder(e) => e.process(frame),
            CatalogExtractor::Selected(p) => AgentFeatures::from_masks(&p.masks(frame)),
        }
    }

    /// The feature server's per-frame function: `out` gets the masks, the frame's header and
    /// stamps, the catalog's fingerprint and the nanoseconds the masks took.
    pub fn process_frame(&mut self, frame: &TrackFrame, out: &mut FeatureFrame) -> u64 {
        let ball = match self {
            CatalogExtractor::Tag(e) => return e.process_frame(frame, out),
            CatalogExtractor::Selected(p) => return p.process_frame(frame, out),
            CatalogExtractor::Team(_) | CatalogExtractor::Holder(_) => self.catalog(),
        };
        let start = std::time::Instant::now();
        let features = self.process(frame);
        write_masks(&features, &mut out.agent);
        let ns = start.elapsed().as_nanos() as u64;
        out.header = frame.header;
        out.t_frame = frame.t_frame;
        out.compute_ns = ns;
        out.plan_id = ball.fingerprint();
        out.num_values = 0;
        out.functions = ball.functions(features.unary.iter().flatten().count()) as u32;
        out.stamps = frame.stamps;
        ns
    }
}

/// `features` as a feature frame's masks (every field written): the inverse of
/// [`AgentFeatures::from_masks`].
pub fn write_masks(features: &AgentFeatures, out: &mut AgentMasks) {
    let n = features.agents.min(MAX_AGENTS);
    *out = bytemuck::Zeroable::zeroed();
    out.agents = n as u32;
    for i in 0..n {
        if let Some(bits) = features.unary[i] {
            out.present |= 1 << i;
            out.unary[i] = bits;
        }
        out.stay[i] = features.stay[i];
        out.enter[i] = crate::agent::AgentView::enter(features, i);
        out.leave[i] = crate::agent::AgentView::leave(features, i);
        for j in 0..n {
            out.pair[i * MAX_AGENTS + j] = features.pair[i * features.agents + j];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_and_slots_are_inverse_where_the_task_has_them() {
        for catalog in AgentCatalog::ALL {
            for slot in 0..MAX_AGENTS {
                let label = catalog.label_of_slot(slot);
                if catalog == AgentCatalog::Team && slot > 2 {
                    continue;
                }
                assert_eq!(
                    catalog.slot_of_label(label),
                    Some(slot as u8),
                    "{catalog} slot {slot}"
                );
            }
            assert_eq!(catalog.slot_of_label(LABEL_UNKNOWN), None);
        }
        assert_eq!(AgentCatalog::Tag.slot_of_label(LABEL_NONE), None);
        assert_eq!(AgentCatalog::Team.slot_of_label(2), None, "a third class");
        assert_eq!(AgentCatalog::Holder.slot_of_label(LABEL_NONE), Some(0));
        assert_eq!(AgentCatalog::Holder.label_of_slot(0), LABEL_NONE);
        assert_eq!(AgentCatalog::Holder.label_of_slot(4), 3);
    }

    #[test]
    fn each_catalog_has_its_own_fingerprint_and_the_tags_is_unchanged() {
        let prints: Vec<u64> = AgentCatalog::ALL.iter().map(|c| c.fingerprint()).collect();
        assert_eq!(prints[0], agent::fingerprint());
        assert!(prints[0] != prints[1] && prints[1] != prints[2] && prints[0] != prints[2]);
        for c in AgentCatalog::ALL {
            assert_eq!(AgentCatalog::of_fingerprint(c.fingerprint()), Some(c));
            assert_eq!(c.name().parse::<AgentCatalog>(), Ok(c));
        }
        assert!(
            "ball"
                .parse::<AgentCatalog>()
                .unwrap_err()
                .contains("found \"ball\"")
        );
    }

    #[test]
    fn marginals_split_into_the_labels_and_none() {
        let m = [0.1, 0.2, 0.3, 0.4];
        let split = |c: AgentCatalog, slots: &[f64]| {
            let mut out = [f64::NAN; 4];
            let (n, none) = c.write_marginals(slots, &mut out);
            (out[..n].to_vec(), none)
        };
        assert_eq!(split(AgentCatalog::Tag, &m), (m.to_vec(), 0.0));
        assert_eq!(split(AgentCatalog::Holder, &m), (vec![0.2, 0.3, 0.4], 0.1));
        assert_eq!(split(AgentCatalog::Team, &m[..3]), (vec![0.1, 0.2], 0.3));
    }

    #[test]
    fn masks_written_from_features_read_back_the_same() {
        let n = 4;
        let features = AgentFeatures {
            agents: n,
            unary: vec![Some(0b1), None, Some(0b110), Some(1 << 63)],
            pair: (0..n * n)
                .map(|k| {
                    if k % (n + 1) == 0 {
                        0
                    } else {
                        k as u32 | 1 << 31
                    }
                })
                .collect(),
            stay: vec![1, 0, 3, 7],
            enter: vec![0, 1 << 40, 2, 0],
            leave: vec![5, 0, 0, 1],
        };
        let mut masks: AgentMasks = bytemuck::Zeroable::zeroed();
        masks.unary[7] = 99;
        write_masks(&features, &mut masks);
        assert_eq!(AgentFeatures::from_masks(&masks), features);
        assert_eq!(masks.unary[7], 0, "every field is written");
    }
}
