//! The fit's self-checks and verdict (docs/rigging.md, "The fit report"): after the fit, the
//! joints are judged against what any character's skeleton must satisfy, independently of the
//! search's own penalties, so that a wrong fit is not written silently. `marionette rig` writes
//! the result as `fit_report.json` and prints its verdict line.

use glam::DVec3;

use crate::fit::anatomy::ProportionsUsed;
use crate::fit::field::SignedDistance;
use crate::fit::orient::{Axis, Up};
use crate::fit::pieces::MeshFigures;
use crate::fit::skeleton::FitSkeleton;
use crate::fit::symmetry::MirrorPlane;

/// Spine joints may lie this fraction of the height off the mirror plane.
pub const SPINE_LIMIT: f64 = 0.04;
/// A joint may lie this fraction of the height from its partner's mirror image.
pub const MIRROR_LIMIT: f64 = 0.06;
/// A joint may lie this fraction of the height outside the surface.
pub const INSIDE_LIMIT: f64 = 0.01;
/// A bone may be this many times longer or shorter than its rest proportion.
pub const LENGTH_LIMIT: f64 = 2.5;
/// Bones shorter than this fraction of the height at rest are too small to judge by ratio.
const SHORT_BONE: f64 = 0.03;
/// Feet may lie this fraction of the height above the mesh's lowest point.
pub const FEET_LIMIT: f64 = 0.1;
/// A leaf may stop this fraction of the height (beyond its local radius) short of the
/// surface ahead of it.
pub const EXTREMITY_LIMIT: f64 = 0.06;
/// The head's bone (to the top of the skull) may turn this many degrees from its rest direction.
pub const HEAD_TURN_LIMIT: f64 = 45.0;
/// Pinned joints may lie this many times farther apart than their rest path allows.
pub const PIN_STRETCH_LIMIT: f64 = 1.5;
/// The line between the hips may tilt this many degrees further from level than the rest
/// skeleton's. A pelvis tilts sideways a few degrees standing and under 10 walking; sveta's
/// fits lie within 3 (16 on the BVH's), mid-walk ones that are right within 17, and those with
/// a hip sunk into its thigh 27 to 34 (docs/rigging.md, "The fit report").
pub const PELVIS_TILT_LIMIT: f64 = 20.0;

/// One check: its figure, its limit and the joint that gave the figure.
#[derive(Clone, Debug, PartialEq)]
pub struct Check {
    pub name: &'static str,
    /// What is measured, in words.
    pub what: &'static str,
    /// False when it does not apply (an asymmetric mesh, no pins); it then passes.
    pub applies: bool,
    pub passed: bool,
    pub value: f64,
    pub limit: f64,
    pub joint: Option<String>,
    /// What the figure means for this fit, and what to try when it fails.
    pub detail: String,
}

/// Every check of one fit, with the mirror plane found.
#[derive(Clone, Debug, PartialEq)]
pub struct FitReport {
    pub plane: MirrorPlane,
    /// The plane's x in mesh coordinates.
    pub plane_x_mesh: f64,
    pub checks: Vec<Check>,
    /// The mesh's proportions as measured, and whether the fit took them (docs/rigging.md,
    /// "Anatomy"); `None` when the mesh says nothing (no crotch below the root, no legs).
    pub proportions: Option<ProportionsUsed>,
    /// The arms turned to the mesh's pose before the second embedding: the joint each turned
    /// about and by how many degrees (docs/rigging.md, "Anatomy").
    pub arms_turned: Vec<(String, f64)>,
    /// The arms stretched to reach the extremities their leaves stopped short of: the joint
    /// each scaled about (its shoulder, or the joint it leaves when its clavicle lies in line
    /// with it) and the factor (docs/rigging.md, "Anatomy").
    pub arms_stretched: Vec<(String, f64)>,
    /// The trunk (root, spine, head) lifted to the head's extremity it had sunk below, the legs
    /// and arms staying: the lift as a fraction of the height (docs/rigging.md, "Anatomy").
    pub spine_lifted: Option<f64>,
    /// The hips put at the rest skeleton's offsets from the root: the mesh did not tell them
    /// apart, as in a skirt modelled as one closed piece (docs/rigging.md, "Anatomy").
    pub hips_parted: bool,
    /// The knees and elbows moved to where their limb narrows: the joint, and where it lay and
    /// where it went as fractions of its limb from the limb's start (docs/rigging.md, "Knees
    /// and elbows at a narrowing").
    pub limbs_bent: Vec<(String, f64, f64)>,
    /// Where the head's leaf was held after its chain bent into the face, in mesh coordinates
    /// (turned back by `--up` in `embed::rig_files`, as the bridges' ends are; docs/rigging.md,
    /// "A head bent into the face").
    pub head_held: Option<DVec3>,
    /// The edges that joined a cut inside (docs/rigging.md, "Several pieces and open meshes"):
    /// the parts the graph fell into, and each bridge's ends in mesh coordinates.
    pub bridges: Option<Bridges>,
    /// Open pieces enclosing no volume (hair cards), and garments (open pieces a larger piece
    /// passes through: `mesh.garment_pieces` of them), left out of the fit (docs/rigging.md,
    /// "Several pieces and open meshes").
    pub sheets: usize,
    /// How the mesh is made and what was mended before the fit: pieces, holes, joined
    /// vertices, turned faces (docs/rigging.md, "Several pieces and open meshes").
    pub mesh: MeshFigures,
}

/// The sphere graph's parts joined by bridges (`fit/bridge.rs`).
#[derive(Clone, Debug, PartialEq)]
pub struct Bridges {
    /// The parts the graph fell into, crumbs included.
    pub parts: usize,
    /// Each bridge's ends, mesh coordinates.
    pub ends: Vec<(DVec3, DVec3)>,
}

impl Bridges {
    /// `rig`'s line.
    pub fn line(&self) -> String {
        format!(
            "the mesh's inside fell into {} parts that no sphere edge joins (pieces that only nearly touch, or limbs too thin for a sphere); {} bridges across gaps and thin limbs joined them",
            self.parts,
            self.ends.len()
        )
    }
}

impl FitReport {
    pub fn passed(&self) -> bool {
        self.checks.iter().all(|c| c.passed)
    }

    pub fn failures(&self) -> impl Iterator<Item = &Check> {
        self.checks.iter().filter(|c| !c.passed)
    }

    /// One line: the verdict, the symmetry found and the first failure when there is one.
    pub fn verdict_line(&self) -> String {
        let symmetry = if self.plane.symmetric {
            format!(
                "symmetric about x = {:.4} (mirrored surface median {:.2} %, 90 % within {:.2} % of the height)",
                self.plane_x_mesh,
                self.plane.median * 100.0,
                self.plane.p90 * 100.0
            )
        } else {
            format!(
                "not mirror-symmetric (mirrored surface median {:.2} %, 90 % within {:.2} % of the height): no symmetry used",
                self.plane.median * 100.0,
                self.plane.p90 * 100.0
            )
        };
        let applied = self.checks.iter().filter(|c| c.applies).count();
        match self.failures().next() {
            None => format!("fit good: {applied} checks passed; mesh {symmetry}"),
            Some(c) => format!(
                "fit POOR: check `{}` failed{}: {}",
                c.name,
                c.joint
                    .as_deref()
                    .map(|j| format!(" at joint `{j}`"))
                    .unwrap_or_default(),
                c.detail
            ),
        }
    }

    /// `fit_report.json`.
    pub fn to_json(&self) -> String {
        let checks: Vec<serde_json::Value> = self
            .checks
            .iter()
            .map(|c| {
                serde_json::json!({
                    "name": c.name,
                    "what": c.what,
                    "applies": c.applies,
                    "passed": c.passed,
                    "value": finite(c.value),
                    "limit": finite(c.limit),
                    "joint": c.joint,
                    "detail": c.detail,
                })
            })
            .collect();
        let value = serde_json::json!({
            "verdict": if self.passed() { "good" } else { "poor" },
            "verdict_line": self.verdict_line(),
            "symmetry": {
                "symmetric": self.plane.symmetric,
                "plane_x": finite(self.plane_x_mesh),
                "mirrored_median": finite(self.plane.median),
                "mirrored_p90": finite(self.plane.p90),
                "limits": {
                    "median": crate::fit::symmetry::SYMMETRIC_MEDIAN,
                    "p90": crate::fit::symmetry::SYMMETRIC_P90,
                },
            },
            "proportions": self.proportions.as_ref().map(|p| serde_json::json!({
                "crotch": finite(p.crotch),
                "legs": finite(p.legs),
                "upper": finite(p.upper),
                "head_base": p.head_base.map(|(rest, mesh)| serde_json::json!({
                    "rest": finite(rest),
                    "mesh": finite(mesh),
                })),
                "thorax_in_neck": p.torso.map(|(spine, chain)| serde_json::json!({
                    "spine": finite(spine),
                    "neck_and_head": finite(chain),
                })),
                "hem": p.hem.map(finite),
                "applied": p.applied,
                "dead_band": crate::fit::anatomy::DEAD_BAND,
                "detail": p.detail,
            })),
            "arms_turned": self.arms_turned.iter().map(|(joint, degrees)| serde_json::json!({
                "about": joint,
                "degrees": finite(*degrees),
            })).collect::<Vec<_>>(),
            "arms_stretched": self.arms_stretched.iter().map(|(joint, factor)| serde_json::json!({
                "about": joint,
                "factor": finite(*factor),
            })).collect::<Vec<_>>(),
            "limbs_bent": self.limbs_bent.iter().map(|(joint, from, to)| serde_json::json!({
                "joint": joint,
                "from": finite(*from),
                "to": finite(*to),
            })).collect::<Vec<_>>(),
            "spine_lifted": self.spine_lifted.map(finite),
            "hips_parted": self.hips_parted,
            "head_held": self.head_held.map(|p| [finite(p.x), finite(p.y), finite(p.z)]),
            "sheets": self.sheets,
            "mesh": {
                "pieces": self.mesh.pieces,
                "open_pieces": self.mesh.open_pieces,
                "sheets": self.mesh.sheet_pieces,
                "garments": self.mesh.garment_pieces,
                "pieces_turned_outward": self.mesh.reversed_pieces,
                "boundary_edges": self.mesh.boundary_edges,
                "boundary_length": finite(self.mesh.boundary_length),
                "non_manifold_edges": self.mesh.non_manifold_edges,
                "inner_triangles": self.mesh.inner_triangles,
                "welded_vertices": self.mesh.welded,
                "faces_turned": self.mesh.rewound,
                "repeated_faces": self.mesh.repeated_faces,
            },
            "bridges": self.bridges.as_ref().map(|b| serde_json::json!({
                "parts": b.parts,
                "ends": b.ends.iter().map(|(from, to)| [
                    [finite(from.x), finite(from.y), finite(from.z)],
                    [finite(to.x), finite(to.y), finite(to.z)],
                ]).collect::<Vec<_>>(),
            })),
            "units": "fractions of the mesh's height, except where a check says otherwise",
            "checks": checks,
        });
        let mut text = serde_json::to_string_pretty(&value).unwrap_or_default();
        text.push('\n');
        text
    }
}

/// JSON has no infinity or NaN: such a figure is written as null.
fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

/// What the checks read. Positions in the unit frame; `height` is the mesh's there.
pub struct FitState<'a> {
    pub skeleton: &'a FitSkeleton,
    pub joints: &'a [DVec3],
    /// The exact signed distance (nearest triangle, winding-number sign): thin parts such as
    /// flat hands are thinner than the octree's tolerance.
    pub field: &'a dyn SignedDistance,
    /// The mesh's vertices.
    pub vertices: &'a [DVec3],
    pub plane: MirrorPlane,
    pub height: f64,
    /// The lowest point of the mesh (unit frame y).
    pub bottom: f64,
    /// Per joint, its pin (unit frame).
    pub pins: &'a [Option<DVec3>],
    /// Why the search stopped early, when it did (its partial embedding was completed
    /// greedily).
    pub search_stopped: Option<String>,
    /// How the mesh was turned for the fit (`--up`, `--front`), for the hints that name a
    /// flag.
    pub up: Up,
}

const HINT: &str = "try --pin JOINT=X,Y,Z for the joints that went astray (look at \
    --debug-picture), --drop limbs the mesh does not have, or a skeleton in the mesh's pose";

/// Runs every check.
pub fn check_fit(state: &FitState, plane_x_mesh: f64) -> FitReport {
    let checks = vec![
        search_check(state),
        spine_check(state),
        mirror_check(state),
        inside_check(state),
        length_check(state),
        head_check(state),
        head_turn_check(state),
        feet_check(state),
        pelvis_check(state),
        facing_check(state),
        extremity_check(state),
        pin_check(state),
    ];
    FitReport {
        plane: state.plane,
        plane_x_mesh,
        checks,
        proportions: None,
        arms_turned: Vec::new(),
        arms_stretched: Vec::new(),
        limbs_bent: Vec::new(),
        spine_lifted: None,
        hips_parted: false,
        head_held: None,
        bridges: None,
        sheets: 0,
        mesh: MeshFigures::default(),
    }
}

fn check(
    name: &'static str,
    what: &'static str,
    value: f64,
    limit: f64,
    joint: Option<String>,
    detail: String,
) -> Check {
    Check {
        name,
        what,
        applies: true,
        passed: value <= limit,
        value,
        limit,
        joint,
        detail,
    }
}

fn not_applied(name: &'static str, what: &'static str, limit: f64, why: &str) -> Check {
    Check {
        name,
        what,
        applies: false,
        passed: true,
        value: f64::NAN,
        limit,
        joint: None,
        detail: why.to_string(),
    }
}

/// Why the checks against the mirror plane do not apply to an asymmetric mesh.
const NOT_SYMMETRIC: &str = "the mesh is not mirror-symmetric";

/// A check whose value is the worst joint's distance in shares of the mesh height, limited in
/// the same unit; its detail says where `joint` lies (`place`: "off the mirror plane") in
/// percent, the wording every such check shares.
fn height_check(
    name: &'static str,
    what: &'static str,
    value: f64,
    limit: f64,
    joint: &str,
    place: &str,
) -> Check {
    let detail = format!(
        "`{joint}` lies {:.2} % of the height {place} (limit {:.0} %); {HINT}",
        value * 100.0,
        limit * 100.0
    );
    check(name, what, value, limit, Some(joint.to_string()), detail)
}

/// The largest of `f` over `joints`, and the joint that gave it.
fn worst(joints: impl Iterator<Item = usize>, f: impl Fn(usize) -> f64) -> Option<(f64, usize)> {
    joints
        .map(|j| (f(j), j))
        .filter(|(v, _)| v.is_finite())
        .fold(None, |best, (v, j)| match best {
            Some((b, _)) if b >= v => best,
            _ => Some((v, j)),
        })
}

fn search_check(s: &FitState) -> Check {
    let what = "the search finished within its node and time budget";
    match &s.search_stopped {
        None => check("search", what, 0.0, 0.0, None, "finished".into()),
        Some(why) => check(
            "search",
            what,
            1.0,
            0.0,
            None,
            format!(
                "{why}; its deepest partial embedding was completed greedily, so the fit is \
                 a guess; raise --max-nodes or --max-seconds, or {HINT}"
            ),
        ),
    }
}

fn spine_check(s: &FitState) -> Check {
    let what = "largest distance of a spine, neck or head joint from the mirror plane";
    if !s.plane.symmetric {
        return not_applied("spine_on_plane", what, SPINE_LIMIT, NOT_SYMMETRIC);
    }
    let sk = s.skeleton;
    let found = worst((0..sk.len()).filter(|&j| sk.central[j]), |j| {
        (s.joints[j].x - s.plane.x).abs() / s.height
    });
    let Some((value, j)) = found else {
        return not_applied("spine_on_plane", what, SPINE_LIMIT, "no central joints");
    };
    let place = "off the mirror plane";
    height_check(
        "spine_on_plane",
        what,
        value,
        SPINE_LIMIT,
        &sk.names[j],
        place,
    )
}

fn mirror_check(s: &FitState) -> Check {
    let what = "largest distance of a joint from its partner's mirror image";
    if !s.plane.symmetric {
        return not_applied("mirror_pairs", what, MIRROR_LIMIT, NOT_SYMMETRIC);
    }
    let sk = s.skeleton;
    let found = worst(
        (0..sk.len()).filter(|&j| sk.mirror[j].is_some_and(|m| m > j)),
        |j| {
            let m = sk.mirror[j].unwrap_or(j);
            s.plane.mirror(s.joints[j]).distance(s.joints[m]) / s.height
        },
    );
    let Some((value, j)) = found else {
        return not_applied("mirror_pairs", what, MIRROR_LIMIT, "no symmetric pairs");
    };
    let partner = sk.mirror[j].map_or(String::new(), |m| sk.names[m].clone());
    let place = format!("from the mirror image of `{partner}`");
    height_check(
        "mirror_pairs",
        what,
        value,
        MIRROR_LIMIT,
        &sk.names[j],
        &place,
    )
}

fn inside_check(s: &FitState) -> Check {
    let what = "largest distance of a searched joint outside the mesh's surface (negative: inside)";
    let sk = s.skeleton;
    // Joints placed along their parent after the search (thumbs, fingers, toes) are extended by
    // their rest length, not fitted: in a thin hand their tips may end a little outside, which
    // says nothing about whether the fit went astray.
    let (value, j) = worst((0..sk.len()).filter(|&j| !sk.placed_after[j]), |j| {
        s.field.signed_distance(s.joints[j]) / s.height
    })
    .unwrap_or((f64::NAN, 0));
    let place = "outside the surface";
    height_check("inside", what, value, INSIDE_LIMIT, &sk.names[j], place)
}

/// The fitted skeleton's size relative to the rest one: total bone length over total rest
/// length, over the searched bones.
fn fitted_scale(s: &FitState) -> f64 {
    let sk = s.skeleton;
    let (mut fitted, mut rest) = (0.0, 0.0);
    for j in 0..sk.len() {
        if let Some(p) = sk.parents[j]
            && !sk.placed_after[j]
        {
            fitted += s.joints[j].distance(s.joints[p]);
            rest += sk.bone_length(j);
        }
    }
    if fitted > 0.0 && rest > 0.0 {
        fitted / rest
    } else {
        1.0
    }
}

fn length_check(s: &FitState) -> Check {
    let what = "largest factor by which a bone is longer or shorter than its rest proportion";
    let sk = s.skeleton;
    let scale = fitted_scale(s);
    let found = worst(
        (0..sk.len()).filter(|&j| {
            sk.parents[j].is_some() && sk.bone_length(j) * scale >= SHORT_BONE * s.height
        }),
        |j| {
            let p = sk.parents[j].unwrap_or(j);
            let ratio = s.joints[j].distance(s.joints[p]) / (sk.bone_length(j) * scale);
            if ratio > 0.0 {
                ratio.max(1.0 / ratio)
            } else {
                f64::INFINITY
            }
        },
    );
    let Some((value, j)) = found else {
        return not_applied("bone_lengths", what, LENGTH_LIMIT, "no bones long enough");
    };
    check(
        "bone_lengths",
        what,
        value,
        LENGTH_LIMIT,
        Some(sk.names[j].clone()),
        format!(
            "the bone ending at `{}` is {:.2} times off its rest proportion (limit {LENGTH_LIMIT}); {HINT}",
            sk.names[j], value
        ),
    )
}

/// The head: the highest central leaf at rest; and the shoulders: the joints within two bones
/// below the last branch joint on the head's way down, off the head's chain.
fn head_and_shoulders(sk: &FitSkeleton) -> Option<(usize, Vec<usize>)> {
    let head = sk.head()?;
    let mut chain = vec![head];
    let mut branch = None;
    let mut j = head;
    while let Some(p) = sk.parents[j] {
        if sk.searched_children(p).count() >= 2 {
            branch = Some(p);
            break;
        }
        chain.push(p);
        j = p;
    }
    let branch = branch?;
    let mut shoulders = Vec::new();
    for c in sk.searched_children(branch) {
        if chain.contains(&c) {
            continue;
        }
        shoulders.push(c);
        shoulders.extend(sk.searched_children(c));
    }
    (!shoulders.is_empty()).then_some((head, shoulders))
}

fn head_check(s: &FitState) -> Check {
    let what = "largest height of a shoulder joint above the head's joint (must be below)";
    let sk = s.skeleton;
    let Some((head, shoulders)) = head_and_shoulders(sk) else {
        return not_applied(
            "head_above_shoulders",
            what,
            0.0,
            "the skeleton has no head above a branch",
        );
    };
    let (value, j) = worst(shoulders.into_iter(), |j| {
        (s.joints[j].y - s.joints[head].y) / s.height
    })
    .unwrap_or((f64::NAN, head));
    check(
        "head_above_shoulders",
        what,
        value,
        0.0,
        Some(sk.names[j].clone()),
        format!(
            "`{}` lies {:.2} % of the height above the head's joint `{}`; {HINT}",
            sk.names[j],
            value * 100.0,
            sk.names[head]
        ),
    )
}

/// A head chain folded into the face: the head's bone turned from its rest direction (up the
/// skull, in a mesh standing in its rest pose) towards the nose or the back of the head, where
/// the head's top is out of the chain's reach.
fn head_turn_check(s: &FitState) -> Check {
    let what =
        "angle in degrees between the head's bone (to the top of the skull) and its rest direction";
    let sk = s.skeleton;
    let bone = sk
        .head()
        .and_then(|head| sk.parents[head].map(|parent| (head, parent)));
    let Some((head, parent)) = bone else {
        return not_applied(
            "head_upright",
            what,
            HEAD_TURN_LIMIT,
            "the skeleton has no head",
        );
    };
    let rest = (sk.rest[head] - sk.rest[parent]).normalize_or_zero();
    let fitted = (s.joints[head] - s.joints[parent]).normalize_or_zero();
    if rest == DVec3::ZERO || fitted == DVec3::ZERO {
        return not_applied(
            "head_upright",
            what,
            HEAD_TURN_LIMIT,
            "the head's bone has no length",
        );
    }
    let degrees = rest.dot(fitted).clamp(-1.0, 1.0).acos().to_degrees();
    check(
        "head_upright",
        what,
        degrees,
        HEAD_TURN_LIMIT,
        Some(sk.names[head].clone()),
        format!(
            "the bone ending at the head's joint `{}` turns {degrees:.0}° from its rest direction (limit {HEAD_TURN_LIMIT:.0}°): the head chain bends into the face or the back of the head; {HINT}",
            sk.names[head]
        ),
    )
}

fn feet_check(s: &FitState) -> Check {
    let what = "largest height of a foot joint above the mesh's lowest point";
    let sk = s.skeleton;
    let Some((value, j)) = worst((0..sk.len()).filter(|&j| sk.foot[j]), |j| {
        (s.joints[j].y - s.bottom) / s.height
    }) else {
        return not_applied("feet_at_bottom", what, FEET_LIMIT, "no feet");
    };
    check(
        "feet_at_bottom",
        what,
        value,
        FEET_LIMIT,
        Some(sk.names[j].clone()),
        format!(
            "the foot `{}` lies {:.1} % of the height above the bottom of the mesh (limit {:.0} %); {HINT}",
            sk.names[j],
            value * 100.0,
            FEET_LIMIT * 100.0
        ),
    )
}

/// How far the line between two points tilts from level, in degrees.
fn tilt(a: DVec3, b: DVec3) -> f64 {
    let d = b - a;
    d.y.abs()
        .atan2(DVec3::new(d.x, 0.0, d.z).length())
        .to_degrees()
}

/// The hips at the ends of the pelvis bones tilted from level further than the rest skeleton's
/// ([`PELVIS_TILT_LIMIT`]): a hip sunk into its thigh, as where the crotch was misread on a
/// mesh caught mid-stride.
fn pelvis_check(s: &FitState) -> Check {
    let what = "degrees the line between the hips tilts from level beyond the rest skeleton's";
    let sk = s.skeleton;
    let Some((l, r)) = crate::fit::anatomy::pelvis_pair(sk) else {
        return not_applied(
            "pelvis_level",
            what,
            PELVIS_TILT_LIMIT,
            "no pair of hips at the ends of pelvis bones",
        );
    };
    let rest = tilt(sk.rest[l], sk.rest[r]);
    let value = (tilt(s.joints[l], s.joints[r]) - rest).max(0.0);
    let lower = if s.joints[l].y < s.joints[r].y { l } else { r };
    check(
        "pelvis_level",
        what,
        value,
        PELVIS_TILT_LIMIT,
        Some(sk.names[lower].clone()),
        format!(
            "the hips `{}` and `{}` tilt {value:.0}° further from level than the rest skeleton's (limit {PELVIS_TILT_LIMIT:.0}°): `{}` sank into its thigh (on a mesh posed mid-stride, the crotch is misread); {HINT}",
            sk.names[l], sk.names[r], sk.names[lower]
        ),
    )
}

/// The horizontal direction (x, z) of `v`, when it is at least [`LEVEL_SHARE`] of `v`.
fn level_direction(v: DVec3) -> Option<DVec3> {
    let level = DVec3::new(v.x, 0.0, v.z);
    (v.length() > 0.0 && level.length() >= LEVEL_SHARE * v.length()).then(|| level.normalize())
}

/// A foot's vector (from the joint two bones above its leaf, the ankle, to the leaf, the toe
/// tip) counts towards [`facing_check`] when its horizontal part is at least this share of it.
const LEVEL_SHARE: f64 = 0.5;

/// The feet's mean direction turned about the vertical more than this many degrees from the
/// skeleton's: the mesh faces another way ([`facing_check`]). Feet turned out alike (15 to 40°
/// on a duck-footed stance) keep their mean direction.
pub const FACING_LIMIT: f64 = 60.0;

/// The axis label nearest the direction `d` (`+z`, `-x`, ...).
fn axis_name(d: DVec3) -> String {
    match Axis::nearest(d) {
        a @ (Axis::X | Axis::Y | Axis::Z) => format!("+{a}"),
        a => a.to_string(),
    }
}

/// The fitted feet point where the skeleton's do: a mesh facing another way than the skeleton
/// (Pinocchio's convention is +Z; many exports face -Z or +X) fits with its toes in its own
/// toes, which is a good fit and a broken animation (the adaptation turns the feet round while
/// the trunk keeps the mesh's facing). The value is the turn about the vertical of the fitted
/// feet's mean direction from the rest feet's, degrees.
fn facing_check(s: &FitState) -> Check {
    let what = "turn about the vertical of the feet's mean direction (ankle to toe tip) from the skeleton's, degrees";
    let sk = s.skeleton;
    let mut turns = Vec::new();
    let (mut fitted_sum, mut rest_sum) = (DVec3::ZERO, DVec3::ZERO);
    for leaf in (0..sk.len()).filter(|&j| sk.foot[j]) {
        let Some(ankle) = sk.parents[leaf].and_then(|p| sk.parents[p]) else {
            continue;
        };
        let (Some(rest), Some(fitted)) = (
            level_direction(sk.rest[leaf] - sk.rest[ankle]),
            level_direction(s.joints[leaf] - s.joints[ankle]),
        ) else {
            continue;
        };
        turns.push((rest.dot(fitted).clamp(-1.0, 1.0).acos().to_degrees(), leaf));
        fitted_sum += fitted;
        rest_sum += rest;
    }
    let Some(&(_, leaf)) = turns.iter().max_by(|a, b| a.0.total_cmp(&b.0)) else {
        return not_applied("feet_forward", what, FACING_LIMIT, "no level feet");
    };
    // The feet's mean directions: feet turned out alike (a duck's) cancel. Feet pointing
    // apart have no mean direction; their mean turn stands for it.
    let n = turns.len() as f64;
    let value = if fitted_sum.length() >= 0.5 * n && rest_sum.length() >= 0.5 * n {
        let (f, r) = (fitted_sum.normalize(), rest_sum.normalize());
        f.dot(r).clamp(-1.0, 1.0).acos().to_degrees()
    } else {
        turns.iter().map(|t| t.0).sum::<f64>() / n
    };
    // Where the toes point, named in the mesh file's axes (the fit's frame is turned by
    // `--up`/`--front`).
    let in_file = |d: DVec3| axis_name(s.up.from_y_up(d));
    let (faces, skeleton_faces) = (in_file(fitted_sum), in_file(rest_sum));
    // With the skeleton facing +Z (Pinocchio's convention), `--front` names the mesh axis the
    // toes point along in the file, and turns mesh and rig for the fit and the animation.
    let fix = match s.up.facing(Axis::nearest(s.up.from_y_up(fitted_sum))) {
        Ok(turned) if axis_name(rest_sum) == "+z" && turned != s.up => format!(
            "pass `{}` (the axis the mesh faces in its file) to `rig` and to what renders it, or turn the mesh to face {skeleton_faces}",
            turned.flags()
        ),
        _ => format!("turn the mesh to face {skeleton_faces}"),
    };
    check(
        "feet_forward",
        what,
        value,
        FACING_LIMIT,
        Some(sk.names[leaf].clone()),
        format!(
            "the feet point {value:.0}° from the skeleton's (`{}` the most): toes along \
             {faces}, the skeleton's along {skeleton_faces} (limit {FACING_LIMIT:.0}°): the mesh \
             seems to face {faces} where the skeleton faces {skeleton_faces}, and an animation \
             would turn its feet round under a body facing back; {fix}, or give a skeleton \
             facing {faces}",
            sk.names[leaf]
        ),
    )
}

/// Per leaf, how far the mesh goes on beyond it along its bone, less its local radius (unit
/// frame): the largest projection onto the bone's direction of the vertices nearer to the leaf
/// than to any other joint. At an extremity that is about the leaf's own radius; a finger tip
/// left at the wrist owns the whole hand. Projections, not a ray, so that a flat hand thinner
/// than a bone's stray does not end the measure early.
pub(crate) fn beyond_leaves(s: &FitState, leaves: &[usize]) -> Vec<f64> {
    let sk = s.skeleton;
    let mut reach = vec![0.0f64; leaves.len()];
    for &v in s.vertices {
        let nearest = (0..sk.len()).min_by(|&a, &b| {
            s.joints[a]
                .distance_squared(v)
                .total_cmp(&s.joints[b].distance_squared(v))
        });
        let Some(k) = nearest.and_then(|n| leaves.iter().position(|&l| l == n)) else {
            continue;
        };
        let leaf = leaves[k];
        let Some(p) = sk.parents[leaf] else { continue };
        let direction = (s.joints[leaf] - s.joints[p]).normalize_or_zero();
        reach[k] = reach[k].max((v - s.joints[leaf]).dot(direction));
    }
    leaves
        .iter()
        .zip(reach)
        .map(|(&leaf, r)| {
            let radius = (-s.field.signed_distance(s.joints[leaf])).max(0.0);
            (r - radius).max(0.0)
        })
        .collect()
}

fn extremity_check(s: &FitState) -> Check {
    let what =
        "largest length of mesh left beyond a leaf joint along its bone, past its local radius";
    let sk = s.skeleton;
    let leaves: Vec<usize> = (0..sk.len())
        .filter(|&j| !sk.placed_after[j] && sk.searched_children(j).next().is_none() && j != 0)
        .collect();
    let beyond = beyond_leaves(s, &leaves);
    let Some((value, j)) =
        worst(0..leaves.len(), |k| beyond[k] / s.height).map(|(v, k)| (v, leaves[k]))
    else {
        return not_applied("leaves_at_extremities", what, EXTREMITY_LIMIT, "no leaves");
    };
    check(
        "leaves_at_extremities",
        what,
        value,
        EXTREMITY_LIMIT,
        Some(sk.names[j].clone()),
        format!(
            "the mesh goes on {:.1} % of the height beyond the leaf `{}` (limit {:.0} %): it stopped short of the extremity it stands for; {HINT}",
            value * 100.0,
            sk.names[j],
            EXTREMITY_LIMIT * 100.0
        ),
    )
}

/// The rest path length between two joints through their common ancestor.
fn rest_path(sk: &FitSkeleton, a: usize, b: usize) -> f64 {
    let up = |mut k: usize| {
        let mut list = vec![k];
        while let Some(p) = sk.parents[k] {
            list.push(p);
            k = p;
        }
        list
    };
    let (ua, ub) = (up(a), up(b));
    let common = ua.iter().copied().find(|k| ub.contains(k)).unwrap_or(0);
    let sum = |list: &[usize]| -> f64 {
        list.iter()
            .take_while(|&&k| k != common)
            .map(|&k| sk.bone_length(k))
            .sum()
    };
    sum(&ua) + sum(&ub)
}

fn pin_check(s: &FitState) -> Check {
    let what =
        "largest factor by which two pins lie farther apart than the bones between them reach";
    let sk = s.skeleton;
    let pinned: Vec<usize> = (0..sk.len())
        .filter(|&j| s.pins.get(j).is_some_and(|p| p.is_some()))
        .collect();
    if pinned.len() < 2 {
        return not_applied("pins", what, PIN_STRETCH_LIMIT, "fewer than two pins");
    }
    let scale = fitted_scale(s);
    let mut worst_pair = (0.0, pinned[0], pinned[1]);
    for (k, &a) in pinned.iter().enumerate() {
        for &b in &pinned[k + 1..] {
            let (Some(pa), Some(pb)) = (s.pins[a], s.pins[b]) else {
                continue;
            };
            let reach = rest_path(sk, a, b) * scale;
            let stretch = if reach > 0.0 {
                pa.distance(pb) / reach
            } else {
                f64::INFINITY
            };
            if stretch > worst_pair.0 {
                worst_pair = (stretch, a, b);
            }
        }
    }
    let (value, a, b) = worst_pair;
    check(
        "pins",
        what,
        value,
        PIN_STRETCH_LIMIT,
        Some(sk.names[a].clone()),
        format!(
            "the pins of `{}` and `{}` lie {:.2} times farther apart than the bones between them reach (limit {PIN_STRETCH_LIMIT}): they contradict each other; move or remove one",
            sk.names[a], sk.names[b], value
        ),
    )
}
