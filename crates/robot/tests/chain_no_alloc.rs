//! Every SerialChain algorithm runs without allocating (its workspace is fixed-size arrays on
//! the stack), here for N = 7 built from a URDF (the loading itself allocates, once).

#[path = "../../../tests/common/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::allocations;

#[path = "common/arm_urdf.rs"]
mod arm_urdf;
use arm_urdf::arm_urdf;

use robot::{Manipulator, SerialChain, Vector};

#[test]
fn the_algorithms_do_not_allocate() {
    let side = "[joints.j1]\njm = 1e-4\nkr = 100\nfc = 2\n";
    let chain: SerialChain<7> = SerialChain::from_urdf_str(&arm_urdf(7), Some(side)).unwrap();
    let q = Vector::<7>::from_fn(|i, _| 0.3 * i as f64 - 1.0);
    let qd = Vector::<7>::from_fn(|i, _| 0.5 - 0.2 * i as f64);
    let tau = Vector::<7>::from_fn(|i, _| 10.0 - i as f64);
    let mut sink = 0.0;
    let before = allocations();
    for _ in 0..10 {
        sink += chain.crba(&q).sum() + chain.rnea(&q, &qd, &tau).sum();
        sink += chain.generalized_gravity(&q).sum() + chain.coriolis_qd(&q, &qd).sum();
        sink += chain.coriolis_transpose_qd(&q, &qd).sum() + chain.inertia_rate(&q, &qd).sum();
        sink += chain.inertia(&q).sum() + chain.coriolis(&q, &qd).sum();
        sink += chain.n(&q, &qd).sum() + chain.friction(&qd).sum();
        let (b, n) = chain.inertia_and_n(&q, &qd);
        sink += b.sum() + n.sum() + chain.forward_dynamics(&q, &qd, &tau).sum();
    }
    let made = allocations() - before;
    assert!(sink.is_finite());
    assert_eq!(
        made, 0,
        "{made} allocations in 10 rounds of every algorithm"
    );
}
