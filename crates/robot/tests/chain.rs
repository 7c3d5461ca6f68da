//! SerialChain from URDF: equal to the closed-form Planar3 on the project's arm, consistent with
//! itself on a general 3-D chain (the identities between B, Ḃ, C, Cᵀ and the RNEA, fixed joints
//! merged like one link), and every malformed input rejected by name. The independent oracle
//! (Pinocchio, on UR5, Panda, xArm7) is tests/python/test_chain_oracle.py.

use std::f64::consts::PI;
use std::path::PathBuf;

use robot::{
    ChainDescription, ChainError, JointKind, Manipulator, Matrix, Planar3, SerialChain, Vector,
};

#[path = "common/splitmix.rs"]
mod splitmix;
use splitmix::SplitMix64;

fn robots() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("robots")
}

fn smart3() -> SerialChain<3> {
    let dir = robots();
    SerialChain::from_urdf_files(
        &dir.join("smart3_planar.urdf"),
        Some(&dir.join("smart3_planar.toml")),
    )
    .unwrap()
}

/// max |a − b| relative to max |b| (norm-wise: a component near zero is not a relative test).
fn rel<const R: usize, const C: usize>(
    a: &nalgebra::SMatrix<f64, R, C>,
    b: &nalgebra::SMatrix<f64, R, C>,
) -> f64 {
    (a - b).amax() / b.amax().max(f64::MIN_POSITIVE)
}

const SAMPLES: usize = 1000;

#[test]
fn the_projects_urdf_is_planar3_to_1e_12() {
    let chain = smart3();
    let arm = Planar3::default();
    assert_eq!(chain.name(), "smart3_planar");
    assert_eq!(chain.tau_max(), Vector::<3>::new(1825.0, 528.0, 71.0));
    assert!(chain.joints().iter().all(|j| j.kind == JointKind::Revolute));
    let mut rng = SplitMix64(0x5EED_0015);
    let mut worst = [0.0f64; 6];
    for _ in 0..SAMPLES {
        let q = rng.vector::<3>(-PI, PI);
        let qd = rng.vector::<3>(-3.0, 3.0);
        let errs = [
            rel(&chain.inertia(&q), &arm.inertia(&q)),
            rel(&chain.coriolis_qd(&q, &qd), &(arm.coriolis(&q, &qd) * qd)),
            rel(&chain.coriolis(&q, &qd), &arm.coriolis(&q, &qd)),
            rel(&chain.gravity(&q), &arm.gravity(&q)),
            rel(&chain.friction(&qd), &arm.friction(&qd)),
            rel(&chain.n(&q, &qd), &arm.n(&q, &qd)),
        ];
        for (w, e) in worst.iter_mut().zip(errs) {
            *w = w.max(e);
        }
        let (b, n) = chain.inertia_and_n(&q, &qd);
        assert!(rel(&b, &arm.inertia(&q)) < 1e-12 && rel(&n, &arm.n(&q, &qd)) < 1e-12);
        let tau = rng.vector::<3>(-200.0, 200.0);
        let qdd = chain.forward_dynamics(&q, &qd, &tau);
        assert!(rel(&qdd, &arm.forward_dynamics(&q, &qd, &tau)) < 1e-10);
    }
    let names = ["B", "C qd", "C", "g", "friction", "n"];
    for (name, w) in names.iter().zip(worst) {
        assert!(w < 1e-12, "{name}: relative error {w:e}");
    }
}

/// A 4-joint arm in 3-D with every feature the loader handles: revolute and prismatic joints,
/// skewed axes, rotated joint origins (rpy), rotated inertial frames with products of inertia,
/// and `split` fixed joints. `split = false` gives link 2 one inertial; `split = true` hangs half of
/// it on a fixed child link in a rotated frame and attaches joint 3 to that child, which must
/// give the same dynamics.
fn arm4_urdf(split: bool) -> String {
    let joint3_parent = if split { "link2b" } else { "link2" };
    // The fixed joint link2 → link2b: xyz (0.3, 0, 0.05), rpy (0, 0, π/2), i.e. x_2 = R x_2b + p
    // with R = Rz(π/2). Joint 3 sits at (0.45, 0.02, 0) in link2: in link2b, Rᵀ (x − p).
    let (j3_origin, j3_rpy) = if split {
        (
            "0.020000000000000018 -0.15000000000000002 -0.05",
            "0 0 -1.5707963267948966",
        )
    } else {
        ("0.45 0.02 0", "0 0 0")
    };
    // Link 2's inertial: mass 3 at (0.2, 0, 0), inertia diag(0.01, 0.05, 0.05) (+ products).
    // Split: 1.5 of it in link2, 1.5 in link2b at the same place, with the same inertia per kg.
    let link2 = if split {
        r#"<link name="link2"><inertial><origin xyz="0.2 0 0"/><mass value="1.5"/>
           <inertia ixx="0.005" ixy="0.001" ixz="0" iyy="0.025" iyz="0.0005" izz="0.025"/></inertial></link>
           <joint name="split" type="fixed"><parent link="link2"/><child link="link2b"/>
           <origin xyz="0.3 0 0.05" rpy="0 0 1.5707963267948966"/></joint>
           <link name="link2b"><inertial><origin xyz="0 0.1 -0.05" rpy="0 0 -1.5707963267948966"/><mass value="1.5"/>
           <inertia ixx="0.005" ixy="0.001" ixz="0" iyy="0.025" iyz="0.0005" izz="0.025"/></inertial></link>"#
    } else {
        r#"<link name="link2"><inertial><origin xyz="0.2 0 0"/><mass value="3"/>
           <inertia ixx="0.01" ixy="0.002" ixz="0" iyy="0.05" iyz="0.001" izz="0.05"/></inertial></link>"#
    };
    format!(
        r#"<?xml version="1.0"?>
<robot name="arm4">
  <link name="world"/>
  <joint name="mount" type="fixed"><parent link="world"/><child link="base"/>
    <origin xyz="0.1 -0.2 0.3" rpy="0.1 0.2 0.3"/></joint>
  <link name="base"><inertial><mass value="7"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="link1"/>
    <origin xyz="0 0 0.2" rpy="0 0 0.4"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="100" velocity="2"/><dynamics damping="0.5" friction="0.2"/></joint>
  <link name="link1"><inertial><origin xyz="0.01 0.02 0.1" rpy="0.3 -0.2 0.1"/><mass value="4"/>
    <inertia ixx="0.04" ixy="0.001" ixz="-0.002" iyy="0.05" iyz="0.003" izz="0.03"/></inertial></link>
  <joint name="j2" type="continuous"><parent link="link1"/><child link="link2"/>
    <origin xyz="0 0.05 0.25" rpy="1.5707963267948966 0 0"/><axis xyz="0 0.6 0.8"/></joint>
  {link2}
  <joint name="j3" type="prismatic"><parent link="{joint3_parent}"/><child link="link3"/>
    <origin xyz="{j3_origin}" rpy="{j3_rpy}"/><axis xyz="1 1 0"/>
    <limit lower="-0.2" upper="0.2" effort="50" velocity="1"/></joint>
  <link name="link3"><inertial><origin xyz="0.05 0 0" rpy="0 0.5 0"/><mass value="1.2"/>
    <inertia ixx="0.003" ixy="0" ixz="0.0004" iyy="0.004" iyz="0" izz="0.002"/></inertial></link>
  <joint name="j4" type="revolute"><parent link="link3"/><child link="link4"/>
    <origin xyz="0.1 0 0" rpy="0 -0.7 0"/><axis xyz="-1 0 0.2"/>
    <limit lower="-3" upper="3" effort="20" velocity="2"/></joint>
  <link name="link4"><inertial><origin xyz="0.02 0.03 0.04"/><mass value="0.5"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.0012" iyz="0" izz="0.0008"/></inertial></link>
  <joint name="tool" type="fixed"><parent link="link4"/><child link="tool0"/><origin xyz="0 0 0.1"/></joint>
  <link name="tool0"/>
</robot>"#
    )
}

const ARM4_SIDE: &str = r#"
coulomb_velocity = 0.05
[joints.j1]
jm = 1e-4
kr = 100
[joints.j4]
kr = 50
jm = 2e-5
fv = 0.1
tau_max = 15
"#;

fn arm4(split: bool) -> SerialChain<4> {
    SerialChain::from_urdf_str(&arm4_urdf(split), Some(ARM4_SIDE)).unwrap()
}

#[test]
fn the_side_file_and_dynamics_elements_fill_the_drive_data() {
    let chain = arm4(false);
    let j = chain.joints();
    let names: Vec<&str> = j.iter().map(|j| j.name.as_str()).collect();
    assert_eq!(names, ["j1", "j2", "j3", "j4"]);
    let kinds: Vec<JointKind> = j.iter().map(|j| j.kind).collect();
    use JointKind::{Prismatic, Revolute};
    assert_eq!(kinds, [Revolute, Revolute, Prismatic, Revolute]);
    assert_eq!(
        (j[0].kr, j[0].jm, j[0].fv, j[0].fc),
        (100.0, 1e-4, 0.5, 0.2)
    );
    assert_eq!((j[1].kr, j[1].jm, j[1].fv, j[1].fc), (1.0, 0.0, 0.0, 0.0));
    assert_eq!((j[3].kr, j[3].jm, j[3].fv), (50.0, 2e-5, 0.1));
    // A continuous joint has no effort limit; the side file overrides the URDF's.
    assert_eq!(
        chain.tau_max(),
        Vector::<4>::new(100.0, f64::INFINITY, 50.0, 15.0)
    );
    assert!((j[1].axis.norm() - 1.0).abs() < 1e-15 && (j[2].axis.norm() - 1.0).abs() < 1e-15);
    // The base link's mass moves with no joint: it is not part of any body.
    let masses: Vec<f64> = j.iter().map(|j| j.mass).collect();
    assert_eq!(masses, [4.0, 3.0, 1.2, 0.5]);
    let q = Vector::<4>::new(0.3, -0.5, 0.1, 1.0);
    let rotors = chain.inertia(&q) - chain.crba(&q);
    let want = Matrix::<4>::from_diagonal(&Vector::<4>::new(1.0, 0.0, 0.0, 0.05));
    assert!((rotors - want).amax() < 1e-12, "{rotors}");
}

#[test]
fn the_description_keeps_the_position_limits_and_the_reference_keys() {
    let side = format!("{ARM4_SIDE}q_offset = 0.5\nq_amp = 0.1\n[joints.j2]\nq_freq = 0.3\n");
    let d = ChainDescription::from_urdf_str(&arm4_urdf(false), Some(&side)).unwrap();
    // Revolute and prismatic joints keep <limit lower upper>; a continuous joint has none.
    assert_eq!(
        d.position_limits,
        [
            Some((-3.0, 3.0)),
            None,
            Some((-0.2, 0.2)),
            Some((-3.0, 3.0))
        ]
    );
    assert_eq!(d.side.len(), 4);
    assert_eq!(
        (d.side[3].q_offset, d.side[3].q_amp, d.side[3].kr),
        (Some(0.5), Some(0.1), Some(50.0))
    );
    assert_eq!((d.side[1].q_freq, d.side[1].q_offset), (Some(0.3), None));
    assert_eq!(d.side[2], robot::SideJoint::default());
    // The reference keys leave the chain as it is.
    assert_eq!(d.build::<4>().unwrap(), arm4(false));
}

#[test]
fn a_link_split_by_a_fixed_joint_has_the_dynamics_of_the_whole_link() {
    let (whole, split) = (arm4(false), arm4(true));
    let mut rng = SplitMix64(7);
    for _ in 0..200 {
        let q = rng.vector::<4>(-PI, PI);
        let qd = rng.vector::<4>(-2.0, 2.0);
        assert!(rel(&split.inertia(&q), &whole.inertia(&q)) < 1e-12);
        assert!(rel(&split.n(&q, &qd), &whole.n(&q, &qd)) < 1e-12);
        assert!(rel(&split.gravity(&q), &whole.gravity(&q)) < 1e-12);
    }
}

#[test]
fn a_massless_frame_link_is_a_point_mass_merged_into_its_parent() {
    // A tool frame as URDFs ship them: mass 1e-9, no inertia, on a fixed joint (Pinocchio
    // accepts it). It adds its point mass to body 4 and nothing else.
    let frame = arm4_urdf(false).replace(
        r#"<link name="tool0"/>"#,
        r#"<link name="tool0"><inertial><origin xyz="0 0 0"/><mass value="1e-9"/>
           <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>"#,
    );
    let with = SerialChain::<4>::from_urdf_str(&frame, Some(ARM4_SIDE)).unwrap();
    let without = arm4(false);
    assert_eq!(with.joints()[3].mass, 0.5 + 1e-9);
    let mut rng = SplitMix64(3);
    for _ in 0..50 {
        let q = rng.vector::<4>(-PI, PI);
        assert!(rel(&with.inertia(&q), &without.inertia(&q)) < 1e-7);
    }
}

/// The algebra that ties the algorithms together, on the 3-D arm: RNEA = B q̈ + C q̇ + g,
/// C q̇ from the Christoffel matrix equals the RNEA's, Ḃ = C + Cᵀ (so Ḃ − 2C is skew), Cᵀq̇
/// equals the matrix's transpose times q̇, and Ḃ equals a central difference of the CRBA along q̇.
#[test]
fn rnea_crba_and_the_coriolis_forms_agree() {
    let chain = arm4(true);
    let mut rng = SplitMix64(42);
    for _ in 0..300 {
        let q = rng.vector::<4>(-PI, PI);
        let qd = rng.vector::<4>(-3.0, 3.0);
        let qdd = rng.vector::<4>(-5.0, 5.0);
        let b = chain.crba(&q);
        let c = chain.coriolis(&q, &qd);
        let g = chain.generalized_gravity(&q);
        let tau = chain.rnea(&q, &qd, &qdd);
        assert!(rel(&tau, &(b * qdd + c * qd + g)) < 1e-12);
        assert!(rel(&chain.coriolis_qd(&q, &qd), &(c * qd)) < 1e-12);
        assert!(rel(&chain.coriolis_transpose_qd(&q, &qd), &(c.transpose() * qd)) < 1e-12);
        let (bb, beta) = chain.inertia_and_beta(&q, &qd);
        assert_eq!(bb, chain.inertia(&q));
        let beta_ref = g + chain.friction(&qd) - c.transpose() * qd;
        assert!(rel(&beta, &beta_ref) < 1e-12);
        let bdot = chain.inertia_rate(&q, &qd);
        assert!(rel(&bdot, &(c + c.transpose())) < 1e-12);
        let h = 1e-5;
        let fd = (chain.crba(&(q + qd * h)) - chain.crba(&(q - qd * h))) / (2.0 * h);
        assert!(rel(&fd, &bdot) < 1e-8, "{}", rel(&fd, &bdot));
        assert!(b.cholesky().is_some());
    }
}

#[test]
fn aba_solves_the_inverse_dynamics_with_the_rotors() {
    // The 4-joint arm (a prismatic joint, skewed axes, rotors on two joints): q̈ by the
    // articulated-body algorithm against B⁻¹(τ − n) by CRBA, RNEA and Cholesky, and the RNEA of
    // its q̈ back to τ; at a configuration computed near another, the same to rounding.
    let chain = arm4(true);
    let mut rng = SplitMix64(33);
    let mut worst: f64 = 0.0;
    for _ in 0..300 {
        let q = rng.vector::<4>(-PI, PI);
        let qd = rng.vector::<4>(-3.0, 3.0);
        let tau = rng.vector::<4>(-50.0, 50.0);
        let qdd = chain.aba(&q, &qd, &tau);
        let rotors = chain.inertia(&q) - chain.crba(&q);
        let back = chain.rnea(&q, &qd, &qdd) + rotors * qdd;
        worst = worst.max(rel(&back, &tau));
        let (b, n) = chain.inertia_and_n(&q, &qd);
        let f = chain.forward_dynamics(&q, &qd, &tau);
        let by_cholesky = robot::solve_spd(&b, &(tau - n));
        worst = worst.max(rel(&f, &by_cholesky));
        let q_near = q + rng.vector::<4>(-0.01, 0.01);
        let near = chain.configuration_near(&q, &chain.configuration(&q_near));
        let at = chain.forward_dynamics_at(&near, &qd, &tau);
        worst = worst.max(rel(&at, &f));
        assert!(rel(&chain.n_at(&near, &qd), &n) < 1e-13);
    }
    println!("ABA against CRBA + Cholesky: largest relative difference {worst:.2e}");
    assert!(worst < 1e-12, "{worst:e}");
}

/// g = ∂U/∂q with U = Σ m g z_c: central differences of the potential computed from the bodies'
/// centres of mass (forward kinematics written here, independently of the spatial algebra).
#[test]
fn gravity_is_the_gradient_of_the_potential() {
    let chain = arm4(false);
    let potential = |q: &Vector<4>| {
        let (mut r, mut p) = (nalgebra::Matrix3::identity(), nalgebra::Vector3::zeros());
        let mut u = 0.0;
        for (i, j) in chain.joints().iter().enumerate() {
            p += r * j.translation;
            r *= j.rotation;
            match j.kind {
                JointKind::Revolute => {
                    r *= nalgebra::Rotation3::from_axis_angle(
                        &nalgebra::Unit::new_normalize(j.axis),
                        q[i],
                    )
                    .into_inner()
                }
                JointKind::Prismatic => p += r * j.axis * q[i],
            }
            u += j.mass * chain.g() * (p + r * j.com).z;
        }
        u
    };
    let mut rng = SplitMix64(3);
    for _ in 0..100 {
        let q = rng.vector::<4>(-PI, PI);
        let h = 1e-6;
        let grad = Vector::<4>::from_fn(|k, _| {
            let e = Vector::<4>::from_fn(|i, _| if i == k { h } else { 0.0 });
            (potential(&(q + e)) - potential(&(q - e))) / (2.0 * h)
        });
        assert!(rel(&grad, &chain.gravity(&q)) < 1e-8);
    }
}

fn error_of(urdf: &str, side: Option<&str>) -> ChainError {
    ChainDescription::from_urdf_str(urdf, side).unwrap_err()
}

/// Each malformed input gives its own error, naming the element; Display says it in a sentence.
#[test]
fn malformed_input_is_rejected_by_name() {
    let good = arm4_urdf(false);
    let cases: Vec<(String, Option<&str>, ChainError)> = vec![
        (
            good.replace(r#"name="j2" type="continuous""#, r#"name="j2" type="floating""#),
            None,
            ChainError::UnsupportedJoint {
                joint: "j2".into(),
                kind: "floating".into(),
            },
        ),
        (
            good.replace(r#"name="j3" type="prismatic""#, r#"name="j3" type="planar""#),
            None,
            ChainError::UnsupportedJoint {
                joint: "j3".into(),
                kind: "planar".into(),
            },
        ),
        (
            // A second joint into link2: a loop.
            good.replace(
                r#"<link name="tool0"/>"#,
                r#"<link name="tool0"/><joint name="back" type="revolute"><parent link="link4"/>
                   <child link="link2"/><axis xyz="0 0 1"/><limit effort="1" velocity="1"/></joint>"#,
            ),
            None,
            ChainError::Loop {
                link: "link2".into(),
                joints: ["j2".into(), "back".into()],
            },
        ),
        (
            // A second moving joint on link3: a tree, not a chain.
            good.replace(
                r#"<link name="tool0"/>"#,
                r#"<link name="tool0"/><joint name="side" type="revolute"><parent link="link3"/>
                   <child link="extra"/><axis xyz="0 0 1"/><limit effort="1" velocity="1"/></joint>
                   <link name="extra"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>"#,
            ),
            None,
            ChainError::Branching {
                body: r#"the body of joint "j3""#.into(),
                joints: ["j4".into(), "side".into()],
            },
        ),
        (
            good.replace(
                r#"<link name="link4"><inertial><origin xyz="0.02 0.03 0.04"/><mass value="0.5"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.0012" iyz="0" izz="0.0008"/></inertial></link>"#,
                r#"<link name="link4"/>"#,
            ),
            None,
            ChainError::MissingInertial {
                joint: "j4".into(),
                link: Some("link4".into()),
            },
        ),
        (
            good.replace(r#"iyy="0.0012""#, r#"iyy="-0.0012""#),
            None,
            ChainError::InertiaNotPositiveSemiDefinite {
                link: "link4".into(),
                inertia: [0.001, -0.0012, 0.0008, 0.0, 0.0, 0.0],
            },
        ),
        (
            good.replace(r#"<mass value="0.5"/>"#, r#"<mass value="-0.5"/>"#),
            None,
            ChainError::NegativeMass {
                link: "link4".into(),
                mass: -0.5,
            },
        ),
        (
            // A moving body that is only a point mass: no inertia about its own axis.
            good.replace(
                r#"<mass value="0.5"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.0012" iyz="0" izz="0.0008"/>"#,
                r#"<mass value="0.5"/>
    <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>"#,
            ),
            None,
            ChainError::InertiaNotPositiveDefinite {
                link: "body of joint j4".into(),
            },
        ),
        (
            good.clone(),
            Some("[joints.tool]\nkr = 3\n"),
            ChainError::UnknownSideJoint {
                joint: "tool".into(),
            },
        ),
        (
            good.clone(),
            Some("[joints.j1]\nkr = -3\n"),
            ChainError::Value {
                joint: Some("j1".into()),
                key: "kr",
                value: -3.0,
                requirement: "> 0",
            },
        ),
        (
            good.replace(r#"<child link="link3"/>"#, r#"<child link="link9"/>"#),
            None,
            ChainError::UnknownLink {
                joint: "j3".into(),
                link: "link9".into(),
            },
        ),
    ];
    for (urdf, side, want) in cases {
        let got = match ChainDescription::from_urdf_str(&urdf, side) {
            Ok(d) => d.build::<4>().map(|_| ()).unwrap_err(),
            Err(e) => e,
        };
        assert_eq!(got, want);
        assert!(!got.to_string().is_empty());
    }
    // A typo in the side file's keys is caught by the TOML parser, with the key's name.
    let typo = error_of(&good, Some("[joints.j1]\nkr_ = 3\n"));
    assert!(
        matches!(&typo, ChainError::SideFile(m) if m.contains("kr_")),
        "{typo}"
    );
    assert!(matches!(error_of("<robot", None), ChainError::Urdf(_)));
    assert_eq!(
        error_of("<robot name=\"empty\"/>", None),
        ChainError::NotATree {
            detail: "the URDF defines no link".into()
        }
    );
    // More (or fewer) moving joints than the build supports.
    let d = ChainDescription::from_urdf_str(&good, None).unwrap();
    assert_eq!(d.dof(), 4);
    assert_eq!(
        d.build::<3>().unwrap_err(),
        ChainError::JointCount {
            found: 4,
            supported: 3
        }
    );
    assert_eq!(
        d.build::<3>().unwrap_err().to_string(),
        "the chain has 4 moving joints, this build is for exactly 3"
    );
    let msg = ChainError::Loop {
        link: "link2".into(),
        joints: ["j2".into(), "back".into()],
    }
    .to_string();
    assert_eq!(
        msg,
        r#"kinematic loop: link "link2" is the child of both joint "j2" and joint "back""#
    );
}

/// A chain serializes as the arguments of `SerialChain::new` (postcard, the FMU states' format)
/// and reads back equal, bit for bit; read back for another N it is the JointCount error.
#[test]
fn a_chain_round_trips_through_its_serialized_form() {
    let chain = arm4(true);
    let bytes = postcard::to_allocvec(&chain).unwrap();
    let back: SerialChain<4> = postcard::from_bytes(&bytes).unwrap();
    assert_eq!(back, chain);
    let q = Vector::<4>::from_fn(|i, _| 0.2 * i as f64 - 0.3);
    assert_eq!(back.inertia(&q), chain.inertia(&q));
    let wrong = postcard::from_bytes::<SerialChain<3>>(&bytes).unwrap_err();
    assert!(matches!(wrong, postcard::Error::SerdeDeCustom), "{wrong:?}");
}
