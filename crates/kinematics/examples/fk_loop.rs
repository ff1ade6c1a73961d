use nalgebra::{Matrix6xX, Point3};
use pivot_kinematics::Chain;
fn main() {
    let urdf = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/robots/gen3_7dof_instrument.urdf"
    );
    let chain = Chain::from_urdf_file(urdf, "base_link", "tool_tip_link").unwrap();
    let mut data = chain.new_data();
    let mut jac = Matrix6xX::zeros(9);
    let mut q = [0.1f64; 9];
    let t = std::time::Instant::now();
    let mut acc = 0.0;
    let iters = 1_000_000;
    for i in 0..iters {
        q[i % 9] += 1e-7;
        chain.forward_kinematics(&q, &mut data).unwrap();
        chain.point_jacobian(&data, chain.tip(), &Point3::origin(), &mut jac);
        acc += chain
            .point_bias_acceleration(&mut data, chain.tip(), &Point3::origin(), &q)
            .unwrap()[0];
    }
    println!(
        "{:.1} ns per call ({acc})",
        t.elapsed().as_nanos() as f64 / iters as f64
    );
}
