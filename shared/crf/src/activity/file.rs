//! An activity model's file: JSON with the space's spec and fingerprint, the classes, and the
//! nonzero weights by their candidates' names, so a reader sees what was selected.

use std::collections::HashMap;

use seeker_features::space::activity::ActivitySpace;

use super::{ACTIVITY_MODEL_FORMAT, ActivityModel, ActivityModelError, CompiledActivity};

const NONE: &str = "none";

impl ActivityModel {
    /// The file of a compiled model, with what its training says of itself.
    pub fn of_compiled(
        model: &CompiledActivity,
        classes: &[String],
        training: serde_json::Value,
    ) -> Self {
        let space = &model.space;
        let layout = &model.layout;
        let r_n = space.row_candidates();
        let names = space.names();
        let mut weights = Vec::new();
        for (c, class) in classes.iter().enumerate() {
            for (id, name) in names.iter().enumerate() {
                let w = model.weights[c * r_n + id];
                if w != 0.0 {
                    weights.push((class.clone(), name.clone(), w));
                }
            }
        }
        let k = layout.classes;
        let transitions = (0..k)
            .map(|a| {
                (0..k)
                    .map(|b| model.weights[layout.transition(a, b)])
                    .collect()
            })
            .collect();
        let pair_names = space.pair_names();
        let stride = layout.targets.stride;
        let mut target_weights = Vec::new();
        for (c, class) in classes.iter().enumerate() {
            let Some(r) = layout.relational_index(c) else {
                continue;
            };
            for (id, name) in pair_names
                .iter()
                .map(String::as_str)
                .chain([NONE])
                .enumerate()
            {
                let v = model.target_weights[r * stride + id];
                if v != 0.0 {
                    target_weights.push((class.clone(), name.to_string(), v));
                }
            }
        }
        Self {
            format: ACTIVITY_MODEL_FORMAT.to_string(),
            spec: space.spec,
            fingerprint: space.fingerprint(),
            classes: classes.to_vec(),
            relational: layout.relational.clone(),
            exclusive: model.exclusive.clone(),
            weights,
            transitions,
            target_weights,
            training,
        }
    }

    /// The model ready to score, its space rebuilt and checked against the file's.
    pub fn compile(&self) -> Result<CompiledActivity, ActivityModelError> {
        if self.format != ACTIVITY_MODEL_FORMAT {
            return Err(ActivityModelError::Format {
                found: self.format.clone(),
            });
        }
        let space = ActivitySpace::new(self.spec)?;
        let build = space.fingerprint();
        if build != self.fingerprint {
            return Err(ActivityModelError::Fingerprint {
                model: self.fingerprint,
                build,
            });
        }
        let k = self.classes.len();
        if self.relational.len() != k
            || self.transitions.len() != k
            || self.transitions.iter().any(|row| row.len() != k)
        {
            return Err(ActivityModelError::Transitions {
                classes: k,
                found: format!(
                    "{} rows of {:?} (and {} relational flags)",
                    self.transitions.len(),
                    self.transitions.iter().map(Vec::len).collect::<Vec<_>>(),
                    self.relational.len()
                ),
            });
        }
        let class_of: HashMap<&str, usize> = self
            .classes
            .iter()
            .enumerate()
            .map(|(c, n)| (n.as_str(), c))
            .collect();
        let find_class = |name: &str| {
            class_of
                .get(name)
                .copied()
                .ok_or_else(|| ActivityModelError::Unknown {
                    what: "class",
                    name: name.to_string(),
                })
        };
        let layout = super::ActivityLayout::new(&space, &self.relational);
        let candidate: HashMap<String, usize> = space
            .names()
            .into_iter()
            .enumerate()
            .map(|(i, n)| (n, i))
            .collect();
        let mut weights = vec![0.0; layout.len()];
        let r_n = space.row_candidates();
        for (class, name, w) in &self.weights {
            let c = find_class(class)?;
            let id = *candidate
                .get(name)
                .ok_or_else(|| ActivityModelError::Unknown {
                    what: "candidate",
                    name: name.clone(),
                })?;
            weights[c * r_n + id] = *w;
        }
        for (a, row) in self.transitions.iter().enumerate() {
            for (b, w) in row.iter().enumerate() {
                weights[layout.transition(a, b)] = *w;
            }
        }
        let pair: HashMap<String, usize> = space
            .pair_names()
            .into_iter()
            .chain([NONE.to_string()])
            .enumerate()
            .map(|(i, n)| (n, i))
            .collect();
        let mut target_weights = vec![0.0; layout.target_len()];
        let stride = layout.targets.stride;
        for (class, name, v) in &self.target_weights {
            let c = find_class(class)?;
            let r = layout
                .relational_index(c)
                .ok_or_else(|| ActivityModelError::Unknown {
                    what: "relational class",
                    name: class.clone(),
                })?;
            let id = *pair.get(name).ok_or_else(|| ActivityModelError::Unknown {
                what: "pair candidate",
                name: name.clone(),
            })?;
            target_weights[r * stride + id] = *v;
        }
        let mut model = CompiledActivity::new(space, &self.relational, weights, target_weights);
        if !self.exclusive.is_empty() {
            if self.exclusive.len() != k
                || self
                    .exclusive
                    .iter()
                    .zip(&self.relational)
                    .any(|(e, r)| *e && !r)
            {
                return Err(ActivityModelError::Exclusive {
                    classes: k,
                    found: self.exclusive.clone(),
                });
            }
            model.exclusive = self.exclusive.clone();
        }
        Ok(model)
    }
}
