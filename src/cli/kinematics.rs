//! `pivot kinematics`: pose and Jacobian of a point on a URDF chain.

use std::io::{BufWriter, Write};
use std::path::PathBuf;

use clap::Args;
use nalgebra::{Matrix6xX, Point3};
use pivot_kinematics::{Chain, ChainData};
use serde::Serialize;

use super::numbers::parse_list;
use super::{input_error, read_input, CliError};

#[derive(Args, Debug)]
pub struct KinematicsArgs {
    /// The URDF file.
    #[arg(long)]
    urdf: PathBuf,
    /// The chain's base link (the frame everything is expressed in).
    #[arg(long)]
    base: String,
    /// The link the point is fixed on.
    #[arg(long)]
    tip: String,
    /// The point in the tip link's frame (m), as X,Y,Z.
    #[arg(long, default_value = "0,0,0", allow_hyphen_values = true)]
    point: String,
    /// Joint positions in chain order (rad or m), as Q1,Q2,...
    #[arg(
        long,
        allow_hyphen_values = true,
        conflicts_with = "q_file",
        required_unless_present = "q_file"
    )]
    q: Option<String>,
    /// A file with one JSON array of joint positions per line; one output line each.
    #[arg(long)]
    q_file: Option<PathBuf>,
}

/// The printed object: T row-major (the point's frame in the base frame), J linear rows first.
#[derive(Serialize)]
struct Output {
    #[serde(rename = "T")]
    t: [[f64; 4]; 4],
    #[serde(rename = "J")]
    j: Vec<Vec<f64>>,
}

pub fn run(args: KinematicsArgs) -> Result<(), CliError> {
    let chain = Chain::from_urdf_file(&args.urdf, &args.base, &args.tip)
        .map_err(|e| input_error(e.to_string()))?;
    let p = parse_list("--point", &args.point)?;
    if p.len() != 3 {
        return Err(input_error(format!(
            "--point: needs 3 numbers X,Y,Z, got {}",
            p.len()
        )));
    }
    let point = Point3::new(p[0], p[1], p[2]);
    let mut data = chain.new_data();
    let mut jac = Matrix6xX::zeros(chain.dof());
    let stdout = std::io::stdout();
    let mut out = BufWriter::new(stdout.lock());
    let mut emit = |q: &[f64], origin: &str| -> Result<(), CliError> {
        if q.len() != chain.dof() {
            return Err(input_error(format!(
                "{origin}: {} joint positions given, the chain {} → {} has {} joints ({})",
                q.len(),
                args.base,
                args.tip,
                chain.dof(),
                chain
                    .joints()
                    .iter()
                    .map(|j| j.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            )));
        }
        let line = evaluate(&chain, &mut data, &mut jac, q, &point);
        serde_json::to_writer(&mut out, &line).map_err(|e| input_error(e.to_string()))?;
        writeln!(out)
            .and_then(|_| out.flush())
            .map_err(|e| input_error(format!("cannot write output: {e}")))
    };
    match (&args.q, &args.q_file) {
        (Some(q), _) => emit(&parse_list("--q", q)?, "--q"),
        (None, Some(file)) => {
            let text = read_input(file)?;
            for (i, line) in text.lines().enumerate() {
                if line.trim().is_empty() {
                    continue;
                }
                let origin = format!("{}:{}", file.display(), i + 1);
                let q: Vec<f64> = serde_json::from_str(line).map_err(|e| {
                    input_error(format!("{origin}: expected a JSON array of numbers: {e}"))
                })?;
                emit(&q, &origin)?;
            }
            Ok(())
        }
        (None, None) => Err(input_error("give --q or --q-file")),
    }
}

fn evaluate(
    chain: &Chain,
    data: &mut ChainData,
    jac: &mut Matrix6xX<f64>,
    q: &[f64],
    point: &Point3<f64>,
) -> Output {
    // q was checked for length; JSON numbers are finite.
    chain
        .forward_kinematics(q, data)
        .expect("checked joint vector");
    let link = chain.tip();
    let pose = data.link_pose(link);
    let origin = data.point_position(link, point);
    let r = pose.rotation.matrix();
    let mut t = [[0.0; 4]; 4];
    for (i, row) in t.iter_mut().enumerate().take(3) {
        *row = [r[(i, 0)], r[(i, 1)], r[(i, 2)], origin[i]];
    }
    t[3] = [0.0, 0.0, 0.0, 1.0];
    chain.point_jacobian(data, link, point, jac);
    let j = (0..6)
        .map(|row| jac.row(row).iter().copied().collect())
        .collect();
    Output { t, j }
}
