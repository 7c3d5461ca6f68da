//! A generated serial arm as URDF text, for the tests and benchmarks that need an N-joint chain
//! whose inertial values do not matter (no allocation, cost against N): N revolute joints with
//! alternating axes, 0.15 m apart, links lighter outwards, and a fixed tool link. Shared through
//! `#[path]` by crates/robot/tests/chain_no_alloc.rs, fmus/fd/tests/no_alloc.rs and fmus/fd/benches/common/arms.rs.

/// The URDF of the generated N-joint arm (N ≤ 7 keeps every mass positive).
pub fn arm_urdf(n: usize) -> String {
    let axes = [
        "0 0 1", "0 1 0", "0 0 1", "0 -1 0", "0 0 1", "0 1 0", "0 0 1",
    ];
    let mut s = format!(r#"<robot name="arm{n}"><link name="l0"/>"#);
    for i in 0..n {
        s += &format!(
            r#"<joint name="j{k}" type="revolute"><parent link="l{i}"/><child link="l{k}"/>
               <origin xyz="0.01 0.02 0.15" rpy="0.1 0 0.2"/><axis xyz="{axis}"/>
               <limit lower="-3" upper="3" effort="80" velocity="2"/></joint>
               <link name="l{k}"><inertial><origin xyz="0 0.01 0.07"/><mass value="{m}"/>
               <inertia ixx="0.02" ixy="0.001" ixz="0" iyy="0.02" iyz="0" izz="0.01"/></inertial></link>"#,
            k = i + 1,
            axis = axes[i % axes.len()],
            m = 3.0 - 0.3 * i as f64,
        );
    }
    s + &format!(
        r#"<joint name="tool" type="fixed"><parent link="l{n}"/><child link="tcp"/></joint><link name="tcp"/></robot>"#
    )
}
