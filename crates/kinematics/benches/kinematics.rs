//! FK + tip Jacobian + J̇q̇ of the 9-joint instrument chain (goal: ≤ 1 µs per call).

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::{Matrix6xX, Point3};
use pivot_kinematics::Chain;
use pivot_testkit::Rng;

fn bench(c: &mut Criterion) {
    let urdf = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/robots/gen3_7dof_instrument.urdf"
    );
    let chain = Chain::from_urdf_file(urdf, "base_link", "tool_tip_link").unwrap();
    let mut data = chain.new_data();
    let mut jac = Matrix6xX::zeros(chain.dof());
    let mut rng = Rng::seeded(1);
    let states: Vec<(Vec<f64>, Vec<f64>)> = (0..256)
        .map(|_| {
            let q = (0..9).map(|_| rng.uniform(-1.5, 1.5)).collect();
            let dq = (0..9).map(|_| rng.uniform(-1.0, 1.0)).collect();
            (q, dq)
        })
        .collect();
    c.bench_function("calibration/200 dependent multiply-adds", |b| {
        b.iter(|| pivot_testkit::dependent_chain(200, black_box(1.0)))
    });
    let tip = chain.tip();
    let origin = Point3::origin();
    let mut k = 0;
    c.bench_function("fk+jacobian+jdot_qdot/9-joint instrument", |b| {
        b.iter(|| {
            let (q, dq) = &states[k % states.len()];
            k += 1;
            chain.forward_kinematics(black_box(q), &mut data).unwrap();
            chain.point_jacobian(&data, tip, &origin, &mut jac);
            let bias = chain
                .point_bias_acceleration(&data, tip, &origin, black_box(dq))
                .unwrap();
            black_box((&jac, bias));
        })
    });
    c.bench_function("fk/9-joint instrument", |b| {
        b.iter(|| {
            let (q, _) = &states[k % states.len()];
            k += 1;
            chain.forward_kinematics(black_box(q), &mut data).unwrap();
            black_box(data.link_pose(tip));
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
