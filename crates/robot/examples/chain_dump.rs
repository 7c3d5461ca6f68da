//! The rigid-body dynamics of a URDF's serial chain at seeded random states, as JSON on stdout:
//! what tests/python/test_chain_oracle.py compares with Pinocchio.
//!
//! ```text
//! cargo run -p robot --example chain_dump -- ROBOT.urdf [SIDE.toml] [--states K] [--seed S]
//! ```
//!
//! Per state: q, q̇, q̈ and `B` = crba(q), `n` = rnea(q, q̇, 0) = C q̇ + g, `tau` = rnea(q, q̇, q̈),
//! `g`, `ctqd` = Cᵀ q̇ (all without rotors or friction, as Pinocchio's model has none), plus
//! `rotor` (kr² J_m) and `friction` (at q̇) from the side file, and `aba` = aba(q, q̇, `tau`),
//! the forward dynamics by the articulated-body algorithm with the rotors as armature. Revolute q in [−π, π], prismatic
//! q in [−0.5, 0.5] m, q̇ in [−3, 3], q̈ in [−5, 5] per unit. N is a const generic, so the
//! URDF's number of moving joints (1 to 7) picks the instantiation.

use std::f64::consts::PI;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

use robot::{ChainDescription, JointKind, Manipulator, SerialChain, Vector};

#[path = "../tests/common/splitmix.rs"]
mod splitmix;
use splitmix::SplitMix64;

struct Args {
    urdf: PathBuf,
    side: Option<PathBuf>,
    states: usize,
    seed: u64,
}

fn parse_args() -> Result<Args, String> {
    let mut files = Vec::new();
    let (mut states, mut seed) = (10, 1);
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        let mut value = |name: &str| {
            it.next()
                .and_then(|v| v.parse::<u64>().ok())
                .ok_or(format!("{name} needs a non-negative integer"))
        };
        match a.as_str() {
            "--states" => states = value("--states")? as usize,
            "--seed" => seed = value("--seed")?,
            _ if a.starts_with("--") => return Err(format!("unknown option {a}")),
            _ => files.push(PathBuf::from(a)),
        }
    }
    let mut files = files.into_iter();
    let urdf = files
        .next()
        .ok_or("usage: chain_dump ROBOT.urdf [SIDE.toml] [--states K] [--seed S]")?;
    let side = files.next();
    if files.next().is_some() {
        return Err("at most two files: the URDF and the side file".into());
    }
    Ok(Args {
        urdf,
        side,
        states,
        seed,
    })
}

fn push_vector<const N: usize>(out: &mut String, key: &str, v: &Vector<N>) {
    let items: Vec<String> = v.iter().map(|x| format!("{x:?}")).collect();
    let _ = write!(out, "\"{key}\":[{}]", items.join(","));
}

fn dump<const N: usize>(d: &ChainDescription, args: &Args) -> Result<String, String> {
    let chain: SerialChain<N> = d.build().map_err(|e| e.to_string())?;
    let joints = chain.joints();
    let mut rng = SplitMix64(args.seed);
    let mut out = String::new();
    let names: Vec<String> = joints.iter().map(|j| format!("{:?}", j.name)).collect();
    let _ = write!(
        out,
        "{{\"robot\":{:?},\"joints\":[{}],\"states\":[",
        chain.name(),
        names.join(",")
    );
    for k in 0..args.states {
        let q = Vector::<N>::from_fn(|i, _| match joints[i].kind {
            JointKind::Revolute => rng.uniform(-PI, PI),
            JointKind::Prismatic => rng.uniform(-0.5, 0.5),
        });
        let qd = Vector::<N>::from_fn(|_, _| rng.uniform(-3.0, 3.0));
        let qdd = Vector::<N>::from_fn(|_, _| rng.uniform(-5.0, 5.0));
        let b = chain.crba(&q);
        let rows: Vec<String> = b
            .row_iter()
            .map(|r| {
                let r: Vec<String> = r.iter().map(|x| format!("{x:?}")).collect();
                format!("[{}]", r.join(","))
            })
            .collect();
        out.push_str(if k == 0 { "{" } else { ",{" });
        push_vector(&mut out, "q", &q);
        out.push(',');
        push_vector(&mut out, "qd", &qd);
        out.push(',');
        push_vector(&mut out, "qdd", &qdd);
        let _ = write!(out, ",\"B\":[{}],", rows.join(","));
        push_vector(
            &mut out,
            "n",
            &(chain.coriolis_qd(&q, &qd) + chain.generalized_gravity(&q)),
        );
        out.push(',');
        let tau = chain.rnea(&q, &qd, &qdd);
        push_vector(&mut out, "tau", &tau);
        out.push(',');
        push_vector(&mut out, "aba", &chain.aba(&q, &qd, &tau));
        out.push(',');
        push_vector(&mut out, "g", &chain.generalized_gravity(&q));
        out.push(',');
        push_vector(&mut out, "ctqd", &chain.coriolis_transpose_qd(&q, &qd));
        out.push(',');
        push_vector(&mut out, "rotor", &(chain.inertia(&q) - b).diagonal());
        out.push(',');
        push_vector(&mut out, "friction", &chain.friction(&qd));
        out.push('}');
    }
    out.push_str("]}\n");
    Ok(out)
}

fn run() -> Result<String, String> {
    let args = parse_args()?;
    let d = ChainDescription::from_files(&args.urdf, args.side.as_deref())
        .map_err(|e| format!("{}: {e}", args.urdf.display()))?;
    match d.dof() {
        1 => dump::<1>(&d, &args),
        2 => dump::<2>(&d, &args),
        3 => dump::<3>(&d, &args),
        4 => dump::<4>(&d, &args),
        5 => dump::<5>(&d, &args),
        6 => dump::<6>(&d, &args),
        7 => dump::<7>(&d, &args),
        n => Err(format!(
            "{}: {n} moving joints; chain_dump is built for 1 to 7",
            args.urdf.display()
        )),
    }
}

fn main() -> ExitCode {
    match run() {
        Ok(json) => {
            print!("{json}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("chain_dump: {e}");
            ExitCode::FAILURE
        }
    }
}
