//! The two arm models of the physics plant (`physics.arm`) on the bundled physics scenes:
//! both keep every limit, commanded and measured, and what the port measures agrees within
//! the tolerances scenes/README.md states ("The arm model"). The joint-space arm tracks
//! its commands more closely (its motors' implicit law is solved exactly, where the
//! multibody's one solver iteration leaves about one period of lag), so its RCM errors are
//! smaller; the cannula's displacement and the contact force, which the port's geometry
//! and the body wall set, agree closely.

use std::path::Path;

use pivot_twin::{run, RunOptions, Scene};

/// What one run measured at the port (m, N) and how closely the joints tracked (rad).
#[derive(Debug)]
struct Port {
    rcm_measured_rms_m: f64,
    trocar_displacement_max_m: f64,
    contact_force_max_n: f64,
    tracking_rms_rad: f64,
}

fn measure(file: &str, arm: &str, contact: &str) -> Port {
    measure_with(file, arm, contact, 1)
}

fn measure_with(file: &str, arm: &str, contact: &str, solver_iterations: usize) -> Port {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenes")
        .join(file);
    let scene = Scene::load(
        &path,
        &[
            format!("physics.arm=\"{arm}\""),
            format!("physics.contact=\"{contact}\""),
            format!("physics.solver_iterations={solver_iterations}"),
            "duration_s=4".into(),
        ],
    )
    .unwrap();
    let out = run(&scene, RunOptions::default()).unwrap();
    let crossed: usize = out.trace.violations.iter().map(|c| c.periods).sum();
    let measured: usize = out
        .trace
        .measured_violations
        .iter()
        .map(|c| c.periods)
        .sum();
    assert!(
        crossed == 0 && measured == 0,
        "{file} with the {arm} arm, {contact} contact: {crossed} commanded, {measured} measured limit crossings"
    );
    let t = &out.trace;
    let n = scene.chain.dof();
    let rms = |v: &[f64]| (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt();
    let port = &t.port;
    let tracking: Vec<f64> = (0..t.len() * n).map(|i| t.q_true[i] - t.q_cmd[i]).collect();
    Port {
        rcm_measured_rms_m: rms(&port.iter().map(|p| p.lateral_offset_m).collect::<Vec<_>>()),
        trocar_displacement_max_m: port
            .iter()
            .map(|p| p.trocar_displacement_m)
            .fold(0.0, f64::max),
        contact_force_max_n: port.iter().map(|p| p.contact_force_n).fold(0.0, f64::max),
        tracking_rms_rad: rms(&tracking),
    }
}

#[test]
fn both_arm_models_measure_the_same_port_within_tolerance() {
    for file in ["paper-velocity.toml", "gen3-6dof-translation.toml"] {
        let multibody = measure(file, "multibody", "rapier");
        let joint_space = measure(file, "joint-space", "rapier");
        let own_contact = measure(file, "joint-space", "pivot");
        eprintln!(
            "{file}\n  multibody   {multibody:?}\n  joint-space {joint_space:?}\n  \
             joint-space, pivot's contact {own_contact:?}"
        );
        within_the_arm_model_bands(file, "joint-space", &joint_space, &multibody);
        // Pivot's contact against the multibody given 32 solver iterations, where Rapier's
        // contact has converged: one iteration under-resolves the friction that holds the
        // cannula to the shaft (its largest contact force grows 6× from 1 to 32 iterations
        // on gen3-6dof-translation), pivot's solve converges (scenes/README.md, "The
        // contact model").
        let converged = measure_with(file, "multibody", "rapier", 32);
        eprintln!("  multibody, 32 iterations {converged:?}");
        let band = |what: &str, a: f64, b: f64, lo: f64, hi: f64| {
            let r = a / b;
            assert!(
                (lo..=hi).contains(&r),
                "{file}: pivot's contact against the converged multibody, {what} ratio {r}"
            );
        };
        band(
            "displacement",
            own_contact.trocar_displacement_max_m,
            converged.trocar_displacement_max_m,
            0.85,
            1.15,
        );
        band(
            "contact force",
            own_contact.contact_force_max_n,
            converged.contact_force_max_n,
            0.5,
            2.0,
        );
        band(
            "measured RCM rms",
            own_contact.rcm_measured_rms_m,
            converged.rcm_measured_rms_m,
            0.5,
            2.0,
        );
        band(
            "tracking rms",
            own_contact.tracking_rms_rad,
            multibody.tracking_rms_rad,
            0.0,
            1.0,
        );
        // The contact model alone (the same arm): scenes/README.md "The contact model".
        let ratio = own_contact.trocar_displacement_max_m / joint_space.trocar_displacement_max_m;
        assert!(
            (0.9..=1.1).contains(&ratio),
            "{file}: pivot's contact moves the cannula {ratio}× as far as Rapier's"
        );
        let ratio = own_contact.tracking_rms_rad / joint_space.tracking_rms_rad;
        assert!(
            (0.8..=1.25).contains(&ratio),
            "{file}: tracking {ratio}× Rapier's contact's"
        );
    }
}

/// The bands scenes/README.md states for the joint-space arm against the multibody.
fn within_the_arm_model_bands(file: &str, name: &str, fast: &Port, multibody: &Port) {
    let disp = fast.trocar_displacement_max_m / multibody.trocar_displacement_max_m;
    assert!(
        (0.9..=1.1).contains(&disp),
        "{file}, {name}: displacement ratio {disp}"
    );
    let force = fast.contact_force_max_n / multibody.contact_force_max_n;
    assert!(
        (0.4..=2.0).contains(&force),
        "{file}, {name}: contact force ratio {force}"
    );
    let rcm = fast.rcm_measured_rms_m / multibody.rcm_measured_rms_m;
    assert!(
        (0.2..=1.2).contains(&rcm),
        "{file}, {name}: measured RCM rms ratio {rcm}"
    );
    assert!(
        fast.tracking_rms_rad < multibody.tracking_rms_rad,
        "{file}, {name}: the joint-space arm should track more closely"
    );
}
