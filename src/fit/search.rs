//! The discrete embedding: a best-first (A*) search that gives each reduced joint a sphere
//! centre, parents before children, minimising the weighted penalties of `penalty`, with an
//! admissible lower bound and a node and time budget (docs/rigging.md, "The graph and the search").

use std::cell::RefCell;
use std::cmp::Ordering;
use std::collections::{BinaryHeap, HashMap};
use std::rc::Rc;
use std::time::{Duration, Instant};

use glam::DVec3;

use crate::fit::graph::SphereGraph;
use crate::fit::penalty::{self, WEIGHTS, Weights};
use crate::fit::reduce::ReducedSkeleton;
use crate::fit::skeleton::FitSkeleton;
use crate::fit::split::{cumulative_fractions, points_along};

/// The bounds of one search.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SearchOptions {
    /// Partial embeddings taken off the queue before the search gives up.
    pub max_nodes: usize,
    /// Wall-clock time before the search gives up.
    pub max_time: Duration,
    /// Fat joints may only take this many of the largest spheres.
    pub fat_candidates: usize,
    pub weights: Weights,
    /// The mesh's mirror plane, when it is symmetric (docs/rigging.md, "Symmetry").
    pub mirror: Option<SearchMirror>,
}

/// A symmetric mesh's plane `x = plane` and its height, both in the unit frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SearchMirror {
    pub plane: f64,
    pub height: f64,
}

/// A central joint (spine, neck, head) off the mirror plane by a fraction `f` of the height
/// costs `PLANE_WEIGHT · f²`: 5 % costs 0.05, a quarter of the height is rejected outright.
pub const PLANE_WEIGHT: f64 = 20.0;

/// A joint `f` of the height from its partner's mirror image costs `MIRROR_WEIGHT · f²`.
pub const MIRROR_WEIGHT: f64 = 10.0;

impl Default for SearchOptions {
    /// 500 000 nodes and 20 s: the human skeletons tried here finish in a few thousand nodes and
    /// well under a second; a search that runs past these has lost its way.
    fn default() -> Self {
        SearchOptions {
            max_nodes: 500_000,
            max_time: Duration::from_secs(20),
            fat_candidates: 50,
            weights: WEIGHTS,
            mirror: None,
        }
    }
}

/// The best embedding found.
#[derive(Clone, Debug, PartialEq)]
pub struct Embedding {
    /// Per reduced joint, its graph vertex.
    pub vertices: Vec<usize>,
    /// The weighted penalty sum.
    pub cost: f64,
    /// Partial embeddings expanded.
    pub nodes: usize,
}

/// Why the search found nothing. `joint` is the reduced joint no partial embedding could get
/// past: the deepest one the search never placed.
#[derive(Clone, Debug, PartialEq)]
pub enum SearchFailure {
    /// Every candidate of the joint was rejected or pruned.
    NoEmbedding { joint: usize },
    /// The node budget ran out.
    NodeBudget { joint: usize, nodes: usize },
    /// The time budget ran out.
    TimeBudget { joint: usize, nodes: usize },
}

/// A partial embedding on the queue: the lowest bound first; ties by the deeper one, then by
/// insertion order, so the search is deterministic.
struct Partial {
    bound: f64,
    cost: f64,
    order: u64,
    vertices: Vec<u32>,
}

impl PartialEq for Partial {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}

impl Eq for Partial {}

impl Ord for Partial {
    fn cmp(&self, other: &Self) -> Ordering {
        other
            .bound
            .total_cmp(&self.bound)
            .then_with(|| self.vertices.len().cmp(&other.vertices.len()))
            .then_with(|| other.order.cmp(&self.order))
    }
}

impl PartialOrd for Partial {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

/// Candidate lists of one joint below one parent vertex: `(local cost, vertex)` by cost.
type Candidates = Rc<Vec<(f64, usize)>>;

/// What the search reads: the graph, the skeleton and per-vertex figures computed once.
pub struct Search<'a> {
    graph: &'a SphereGraph,
    reduced: &'a ReducedSkeleton,
    options: SearchOptions,
    /// The lowest sphere centre's height, where feet belong.
    lowest: f64,
    /// Graph distance from the largest sphere, the body's centre.
    from_centre: Vec<f64>,
    fat_set: Vec<usize>,
    /// Per reduced joint that is a leaf, its candidates.
    leaf_sets: Vec<Vec<usize>>,
    all: Vec<usize>,
    /// Per reduced joint: the rest bone vectors of its chain and their cumulative fractions.
    rest_bones: Vec<Vec<DVec3>>,
    fractions: Vec<Vec<f64>>,
    /// Per reduced joint: central (held on the mirror plane of a symmetric mesh).
    central: Vec<bool>,
    /// Per reduced joint: the only vertex it may take, when it is pinned.
    pinned: Vec<Option<[usize; 1]>>,
    memo: RefCell<HashMap<(usize, usize), Candidates>>,
}

impl<'a> Search<'a> {
    pub fn new(
        graph: &'a SphereGraph,
        skeleton: &FitSkeleton,
        reduced: &'a ReducedSkeleton,
        options: SearchOptions,
    ) -> Search<'a> {
        let n = graph.len();
        let lowest = graph
            .spheres()
            .iter()
            .map(|s| s.centre.y)
            .fold(f64::INFINITY, f64::min);
        let mut by_size: Vec<usize> = (0..n).collect();
        by_size.sort_by(|&a, &b| {
            graph
                .sphere(b)
                .radius
                .total_cmp(&graph.sphere(a).radius)
                .then(a.cmp(&b))
        });
        let centre = by_size.first().copied();
        let from_centre: Vec<f64> = (0..n)
            .map(|v| centre.map_or(f64::INFINITY, |c| graph.distance(c, v)))
            .collect();
        let fat_set: Vec<usize> = by_size
            .iter()
            .copied()
            .take(options.fat_candidates)
            .collect();
        // The end of a limb-like run: no neighbour lies farther from the body's centre
        // (ascending, as the filter keeps the order).
        let leaf_set: Vec<usize> = (0..n)
            .filter(|&v| {
                from_centre[v].is_finite()
                    && graph
                        .neighbours(v)
                        .iter()
                        .all(|&(u, _)| from_centre[u] <= from_centre[v])
            })
            .collect();
        // Per leaf, also the ends of runs along its own rest direction (the top of the head,
        // which cartoon ears can make no end of a run away from the body's centre).
        let leaf_sets = reduced
            .joints
            .iter()
            .map(|joint| {
                if !joint.leaf {
                    return Vec::new();
                }
                let along = joint.rest_vector.normalize_or_zero();
                let mut set: Vec<usize> = (0..n)
                    .filter(|&v| {
                        leaf_set.binary_search(&v).is_ok()
                            || (from_centre[v].is_finite()
                                && graph.neighbours(v).iter().all(|&(u, _)| {
                                    (graph.centre(u) - graph.centre(v)).dot(along) <= 0.0
                                }))
                    })
                    .collect();
                set.dedup();
                set
            })
            .collect();
        let mut rest_bones = Vec::with_capacity(reduced.len());
        let mut fractions = Vec::with_capacity(reduced.len());
        for r in &reduced.joints {
            let bones: Vec<DVec3> = r
                .chain
                .iter()
                .map(|&j| {
                    skeleton.rest[j]
                        - skeleton.parents[j].map_or(skeleton.rest[j], |p| skeleton.rest[p])
                })
                .collect();
            let lengths: Vec<f64> = bones.iter().map(|b| b.length()).collect();
            fractions.push(cumulative_fractions(&lengths));
            rest_bones.push(bones);
        }
        Search {
            graph,
            reduced,
            options,
            lowest,
            from_centre,
            fat_set,
            leaf_sets,
            all: (0..n).collect(),
            rest_bones,
            fractions,
            central: reduced
                .joints
                .iter()
                .map(|j| skeleton.central[j.joint])
                .collect(),
            pinned: vec![None; reduced.len()],
            memo: RefCell::new(HashMap::new()),
        }
    }

    /// Pins reduced joints (unit frame, `None` for free ones): a pinned joint may only take the
    /// graph vertex nearest its pin, at no cost of its own; the joints below it are judged
    /// against it as usual (docs/rigging.md, "Pins").
    pub fn with_pins(mut self, pins: &[Option<DVec3>]) -> Search<'a> {
        for (r, pin) in pins.iter().enumerate().take(self.reduced.len()) {
            self.pinned[r] = pin.and_then(|p| {
                (0..self.graph.len())
                    .min_by(|&a, &b| {
                        self.graph
                            .centre(a)
                            .distance(p)
                            .total_cmp(&self.graph.centre(b).distance(p))
                    })
                    .map(|v| [v])
            });
        }
        self.memo.borrow_mut().clear();
        self
    }

    /// The vertices joint `r` may take, before any penalty.
    pub fn candidates(&self, r: usize) -> &[usize] {
        let joint = &self.reduced.joints[r];
        if let Some(only) = &self.pinned[r] {
            only
        } else if joint.fat {
            &self.fat_set
        } else if joint.leaf {
            &self.leaf_sets[r]
        } else {
            &self.all
        }
    }

    /// The terms of joint `r` at vertex `v` that depend on its parent's vertex alone (length,
    /// direction, duplicate, per-bone direction, foot, extremity), weighted and summed; `None`
    /// when one is rejected or passes 1 on its own.
    pub fn local_cost(&self, r: usize, v: usize, parent_vertex: usize) -> Option<f64> {
        let w = &self.options.weights;
        let joint = &self.reduced.joints[r];
        let g = self.graph.distance(parent_vertex, v);
        if !g.is_finite() {
            return None;
        }
        if self.pinned[r].is_some() {
            // The user placed it: nothing about its own position is up for judgement.
            return Some(0.0);
        }
        let from = self.graph.centre(parent_vertex);
        let to = self.graph.centre(v);
        let mut terms = vec![
            w.length * penalty::length(joint.rest_length, g)?,
            w.direction * penalty::direction(joint.rest_vector, to - from)?,
            w.duplicate * penalty::duplicate(v, parent_vertex),
        ];
        let centres: Vec<DVec3> = self
            .graph
            .path(parent_vertex, v)
            .iter()
            .map(|&u| self.graph.centre(u))
            .collect();
        let mut points = vec![from];
        points.extend(points_along(&centres, &self.fractions[r]));
        terms.push(w.bone_direction * penalty::bone_direction(&self.rest_bones[r], &points));
        if joint.foot {
            terms.push(w.foot * penalty::foot(to.y, self.lowest));
        }
        if joint.leaf && !joint.fat {
            terms.push(w.extremity * penalty::extremity(self.graph, v, &self.from_centre));
        }
        if let Some(m) = self.options.mirror
            && self.central[r]
        {
            let off = (to.x - m.plane).abs() / m.height;
            terms.push(PLANE_WEIGHT * off * off);
        }
        if terms.iter().any(|&t| t > 1.0) {
            return None;
        }
        Some(terms.iter().sum())
    }

    /// The candidates of `r` below `parent_vertex` that pass the local terms, cheapest first.
    fn candidates_below(&self, r: usize, parent_vertex: usize) -> Candidates {
        if let Some(found) = self.memo.borrow().get(&(r, parent_vertex)) {
            return found.clone();
        }
        let mut list: Vec<(f64, usize)> = self
            .candidates(r)
            .iter()
            .filter_map(|&v| self.local_cost(r, v, parent_vertex).map(|c| (c, v)))
            .collect();
        list.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let list = Rc::new(list);
        self.memo
            .borrow_mut()
            .insert((r, parent_vertex), list.clone());
        list
    }

    /// The terms of `r` at `v` that depend on the other placed joints (sibling direction,
    /// symmetry, double use, disjoint), weighted; `None` when one passes 1.
    pub fn shared_cost(&self, vertices: &[usize], r: usize, v: usize) -> Option<f64> {
        let w = &self.options.weights;
        let joints = &self.reduced.joints;
        if self.pinned[r].is_some() {
            return Some(0.0);
        }
        let vertex_of = |k: usize| if k == r { v } else { vertices[k] };
        let chain_vector = |k: usize| -> DVec3 {
            joints[k].parent.map_or(DVec3::ZERO, |p| {
                self.graph.centre(vertex_of(k)) - self.graph.centre(vertex_of(p))
            })
        };
        let chain_length = |k: usize| {
            joints[k]
                .parent
                .map_or(0.0, |p| self.graph.distance(vertex_of(p), vertex_of(k)))
        };
        let chain_path = |k: usize| -> Vec<usize> {
            joints[k]
                .parent
                .map_or_else(Vec::new, |p| self.graph.path(vertex_of(p), vertex_of(k)))
        };
        let parent = joints[r].parent;
        let mut sibling = 0.0;
        let mut symmetry = 0.0;
        let mut double_use = 0.0;
        let mut disjoint = 0.0;
        let mut mirrored = 0.0;
        let own_path = chain_path(r);
        let own_length = chain_length(r);
        for k in 0..r {
            if parent.is_some() && joints[k].parent == parent {
                sibling += penalty::sibling_direction(
                    (joints[r].rest_vector, joints[k].rest_vector),
                    (chain_vector(r), chain_vector(k)),
                );
            }
            if joints[r].mirror == Some(k) {
                symmetry += penalty::symmetry(own_length, chain_length(k));
                if let Some(m) = self.options.mirror {
                    let p = self.graph.centre(v);
                    let q = self.graph.centre(vertices[k]);
                    let image = DVec3::new(2.0 * m.plane - p.x, p.y, p.z);
                    let off = image.distance(q) / m.height;
                    mirrored += MIRROR_WEIGHT * off * off;
                }
            }
            if k > 0 {
                double_use += penalty::double_use(&own_path, &chain_path(k))?;
            }
            if !self.is_ancestor(k, r) {
                let via = self.via_common_ancestor(r, k, &chain_length);
                disjoint += penalty::disjoint(via, self.graph.distance(v, vertices[k]));
            }
        }
        let terms = [
            w.direction * sibling,
            w.symmetry * symmetry,
            w.double_use * double_use,
            w.disjoint * disjoint,
            mirrored,
        ];
        if terms.iter().any(|&t| t > 1.0) {
            return None;
        }
        Some(terms.iter().sum())
    }

    fn is_ancestor(&self, a: usize, mut b: usize) -> bool {
        while let Some(p) = self.reduced.joints[b].parent {
            if p == a {
                return true;
            }
            b = p;
        }
        false
    }

    /// The embedded length of the tree path from `a` to `b` through their common ancestor.
    fn via_common_ancestor(&self, a: usize, b: usize, chain_length: &dyn Fn(usize) -> f64) -> f64 {
        let ancestors = |mut k: usize| {
            let mut list = vec![k];
            while let Some(p) = self.reduced.joints[k].parent {
                list.push(p);
                k = p;
            }
            list
        };
        let up_a = ancestors(a);
        let up_b = ancestors(b);
        let common = up_a.iter().copied().find(|k| up_b.contains(k)).unwrap_or(0);
        let sum_to = |list: &[usize]| -> f64 {
            list.iter()
                .take_while(|&&k| k != common)
                .map(|&k| chain_length(k))
                .sum()
        };
        sum_to(&up_a) + sum_to(&up_b)
    }

    /// The lower bound of a partial embedding of joints `0..vertices.len()`: every unplaced
    /// joint whose parent is placed adds its cheapest local cost (the shared terms are never
    /// negative, so this never overestimates). `None` when such a joint has no candidate.
    fn bound(&self, vertices: &[usize]) -> Option<f64> {
        let mut sum = 0.0;
        for c in vertices.len()..self.reduced.len() {
            if let Some(p) = self.reduced.joints[c].parent
                && p < vertices.len()
            {
                sum += self.candidates_below(c, vertices[p]).first()?.0;
            }
        }
        Some(sum)
    }

    /// Runs the search.
    pub fn run(&self) -> Result<Embedding, SearchFailure> {
        self.run_keeping_deepest().map_err(|(failure, _)| failure)
    }

    /// Runs the search; when a budget runs out, completes the deepest partial embedding
    /// greedily (each remaining joint at its cheapest candidate that no term rejects, the
    /// limit of 1 ignored) and returns it with the failure, so that the fit can still be
    /// written, looked at and judged (docs/rigging.md, "The fit report"). A search that found
    /// no embedding at all, or whose greedy completion fails, stays an error.
    pub fn run_or_complete(&self) -> Result<(Embedding, Option<SearchFailure>), SearchFailure> {
        match self.run_keeping_deepest() {
            Ok(embedding) => Ok((embedding, None)),
            Err((failure @ SearchFailure::NoEmbedding { .. }, _)) => Err(failure),
            Err((failure, deepest)) => match self.complete_greedily(deepest) {
                Some(mut embedding) => {
                    embedding.nodes = match failure {
                        SearchFailure::NodeBudget { nodes, .. }
                        | SearchFailure::TimeBudget { nodes, .. } => nodes,
                        SearchFailure::NoEmbedding { .. } => 0,
                    };
                    Ok((embedding, Some(failure)))
                }
                None => Err(failure),
            },
        }
    }

    fn complete_greedily(&self, mut placed: Vec<usize>) -> Option<Embedding> {
        if placed.is_empty() {
            placed.push(*self.candidates(0).first()?);
        }
        let mut cost = 0.0;
        for r in 1..placed.len() {
            let parent = self.reduced.joints[r].parent?;
            cost += self.local_cost(r, placed[r], placed[parent]).unwrap_or(1.0);
            cost += self.shared_cost(&placed[..r], r, placed[r]).unwrap_or(1.0);
        }
        while placed.len() < self.reduced.len() {
            let r = placed.len();
            let parent = self.reduced.joints[r].parent?;
            let (local, shared, v) =
                self.candidates_below(r, placed[parent])
                    .iter()
                    .find_map(|&(local, v)| {
                        self.shared_cost(&placed, r, v)
                            .map(|shared| (local, shared, v))
                    })?;
            cost += local + shared;
            placed.push(v);
        }
        Some(Embedding {
            vertices: placed,
            cost,
            nodes: 0,
        })
    }

    /// The search; on failure also the deepest partial embedding taken off the queue.
    fn run_keeping_deepest(&self) -> Result<Embedding, (SearchFailure, Vec<usize>)> {
        let clock = Instant::now();
        let mut deepest_partial: Vec<usize> = Vec::new();
        let total = self.reduced.len();
        let mut queue = BinaryHeap::new();
        let mut order = 0u64;
        let mut deepest = 0usize;
        for &v in self.candidates(0) {
            let vertices = [v];
            if let Some(bound) = self.bound(&vertices)
                && bound <= 1.0
            {
                queue.push(Partial {
                    bound,
                    cost: 0.0,
                    order,
                    vertices: vec![v as u32],
                });
                order += 1;
                deepest = deepest.max(1);
            }
        }
        let mut nodes = 0;
        while let Some(partial) = queue.pop() {
            let placed: Vec<usize> = partial.vertices.iter().map(|&v| v as usize).collect();
            if placed.len() > deepest_partial.len() {
                deepest_partial = placed.clone();
            }
            if placed.len() == total {
                return Ok(Embedding {
                    vertices: placed,
                    cost: partial.cost,
                    nodes,
                });
            }
            nodes += 1;
            let stuck = deepest.min(total - 1);
            if nodes > self.options.max_nodes {
                return Err((
                    SearchFailure::NodeBudget {
                        joint: stuck,
                        nodes,
                    },
                    deepest_partial,
                ));
            }
            if nodes % 256 == 0 && clock.elapsed() > self.options.max_time {
                return Err((
                    SearchFailure::TimeBudget {
                        joint: stuck,
                        nodes,
                    },
                    deepest_partial,
                ));
            }
            let r = placed.len();
            let Some(parent) = self.reduced.joints[r].parent else {
                continue;
            };
            let candidates = self.candidates_below(r, placed[parent]);
            let mut next = placed.clone();
            next.push(0);
            for &(local, v) in candidates.iter() {
                if partial.cost + local > 1.0 {
                    break;
                }
                let Some(shared) = self.shared_cost(&placed, r, v) else {
                    continue;
                };
                let cost = partial.cost + local + shared;
                if cost > 1.0 {
                    continue;
                }
                next[r] = v;
                let Some(rest) = self.bound(&next) else {
                    continue;
                };
                let bound = cost + rest;
                if bound > 1.0 {
                    continue;
                }
                deepest = deepest.max(r + 1);
                queue.push(Partial {
                    bound,
                    cost,
                    order,
                    vertices: next.iter().map(|&u| u as u32).collect(),
                });
                order += 1;
            }
        }
        Err((
            SearchFailure::NoEmbedding {
                joint: deepest.min(total - 1),
            },
            deepest_partial,
        ))
    }

    /// The full cost of a complete assignment, summed joint by joint as the search sums it;
    /// `None` when a term rejects it. For checking the search against brute force.
    pub fn total_cost(&self, vertices: &[usize]) -> Option<f64> {
        let mut cost = 0.0;
        for (r, &v) in vertices.iter().enumerate() {
            if !self.candidates(r).contains(&v) {
                return None;
            }
        }
        for r in 1..vertices.len() {
            let parent = self.reduced.joints[r].parent?;
            cost += self.local_cost(r, vertices[r], vertices[parent])?;
            cost += self.shared_cost(&vertices[..r], r, vertices[r])?;
        }
        Some(cost)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fit::testing::Figure;
    use crate::formats::pinocchio::InputJoint;

    fn fit(figure: &Figure, rest: &[InputJoint]) -> (SphereGraph, FitSkeleton, ReducedSkeleton) {
        let graph = SphereGraph::new(&figure.body().medial_spheres());
        let height = 0.91;
        let skeleton = FitSkeleton::from_input(rest, None, height).unwrap();
        let reduced = ReducedSkeleton::new(&skeleton);
        (graph, skeleton, reduced)
    }

    #[test]
    fn an_a_pose_figure_takes_its_t_pose_skeleton_limb_for_limb() {
        let figure = Figure::humanoid(45f64.to_radians());
        let (graph, skeleton, reduced) = fit(&figure, &Figure::t_pose().joints);
        let search = Search::new(&graph, &skeleton, &reduced, SearchOptions::default());
        let embedding = search.run().unwrap();
        assert!(embedding.cost < 1.0);
        for (r, joint) in reduced.joints.iter().enumerate() {
            let name = &skeleton.names[joint.joint];
            let found = graph.centre(embedding.vertices[r]);
            let truth = figure.position(name);
            // Within a limb's thickness of the true joint (toes and finger tips lie inside the
            // end sphere of their limb, the head within its ball).
            assert!(
                found.distance(truth) < 0.07,
                "{name}: found {found:?}, true {truth:?}"
            );
        }
    }

    /// Root, two legs and a head: four reduced joints, few enough to try every assignment.
    fn small_rest() -> Vec<InputJoint> {
        Figure::t_pose()
            .joints
            .into_iter()
            .filter(|j| {
                let n = j.name.as_str();
                !(n.contains("shoulder")
                    || n.contains("elbow")
                    || n.contains("wrist")
                    || n.contains("fingers"))
            })
            .collect()
    }

    #[test]
    fn the_search_finds_the_cheapest_assignment_that_brute_force_finds() {
        let figure = Figure::humanoid(45f64.to_radians());
        let rest = small_rest();
        // Re-index parents after the filter: the kept joints keep their order.
        let names: Vec<String> = rest.iter().map(|j| j.name.clone()).collect();
        let full = Figure::t_pose().joints;
        let rest: Vec<InputJoint> = rest
            .iter()
            .map(|j| InputJoint {
                parent: j
                    .parent
                    .map(|p| names.iter().position(|n| *n == full[p].name).unwrap()),
                ..j.clone()
            })
            .collect();
        let (graph, skeleton, reduced) = fit(&figure, &rest);
        assert_eq!(reduced.len(), 4);
        let search = Search::new(&graph, &skeleton, &reduced, SearchOptions::default());
        let found = search.run().unwrap();

        let sets: Vec<Vec<usize>> = (0..4).map(|r| search.candidates(r).to_vec()).collect();
        let mut best = f64::INFINITY;
        for &a in &sets[0] {
            for &b in &sets[1] {
                for &c in &sets[2] {
                    for &d in &sets[3] {
                        if let Some(cost) = search.total_cost(&[a, b, c, d]) {
                            best = best.min(cost);
                        }
                    }
                }
            }
        }
        assert!(best <= 1.0);
        assert!(
            (found.cost - best).abs() < 1e-12,
            "search {} brute force {best}",
            found.cost
        );
        assert!((search.total_cost(&found.vertices).unwrap() - found.cost).abs() < 1e-12);
    }

    #[test]
    fn a_node_budget_of_one_names_the_joint_it_stopped_at() {
        let figure = Figure::humanoid(45f64.to_radians());
        let (graph, skeleton, reduced) = fit(&figure, &Figure::t_pose().joints);
        let options = SearchOptions {
            max_nodes: 1,
            ..SearchOptions::default()
        };
        let failure = Search::new(&graph, &skeleton, &reduced, options)
            .run()
            .unwrap_err();
        assert!(
            matches!(failure, SearchFailure::NodeBudget { nodes: 2, .. }),
            "{failure:?}"
        );
    }

    /// An A-pose (arms 45° below the T of the rest pose) with cartoon ears nearly as long as
    /// the arms, as thick as upper arms, pointing out and 14° up from the sides of the head.
    /// The ears are leaves at the end of limb-like runs, 31° from the arms' rest direction
    /// against the arms' 45°; what makes them lose is what the ASF says beyond Pinocchio's
    /// input: the arm chain's rest bones leave the thorax sideways (per-bone direction, the
    /// ears' paths run up the neck first), the arms lie below the head at rest (sibling
    /// direction), and a chain may not run along a third of another's path (double use).
    /// docs/rigging.md ("Cartoon protrusions") gives the case where they still win.
    #[test]
    fn big_ears_lose_against_the_real_arms() {
        let figure = Figure::humanoid(45f64.to_radians());
        let ears = 0.3;
        let graph = SphereGraph::new(&figure.body_with_ears(ears).medial_spheres());
        let skeleton = FitSkeleton::from_input(&Figure::t_pose().joints, None, 0.91).unwrap();
        let reduced = ReducedSkeleton::new(&skeleton);
        let hand_of = |options: SearchOptions| {
            let search = Search::new(&graph, &skeleton, &reduced, options);
            let embedding = search.run().unwrap();
            let r = reduced
                .joints
                .iter()
                .position(|j| skeleton.names[j.joint] == "lfingers")
                .unwrap();
            graph.centre(embedding.vertices[r])
        };
        let left_ear = figure.ears(ears)[0].1;
        let left_hand = figure.position("lfingers");
        let found = hand_of(SearchOptions::default());
        assert!(
            found.distance(left_hand) < 0.05,
            "the left arm went to {found:?}; hand {left_hand:?}, ear {left_ear:?}"
        );
    }
}
