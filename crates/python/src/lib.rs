//! `pivot._pivot`, the native half of the `pivot` Python package: scenes and their runs,
//! a twin stepped one period at a time, the SNS solver and the URDF chain's kinematics.
//! The pure-Python half (`python/pivot/`) defines the exceptions, the typing stubs, the
//! pandas and Gymnasium conveniences; everything numeric is here, in pivot's own crates.

mod arrays;
mod campaign;
mod chain;
mod errors;
mod interrupt;
mod log;
mod run;
mod scene;
mod solve;
mod state;
mod twin;

use pyo3::prelude::*;

#[pymodule]
fn _pivot(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<scene::Scene>()?;
    m.add_class::<run::Run>()?;
    m.add_class::<twin::Twin>()?;
    m.add_class::<state::State>()?;
    m.add_class::<chain::Chain>()?;
    m.add_function(wrap_pyfunction!(solve::solve, m)?)?;
    m.add_function(wrap_pyfunction!(campaign::campaign, m)?)?;
    Ok(())
}
