use twin::hydro::{load, memory, Dimensions, Dof};
fn main() {
    let p = std::env::args().nth(1).unwrap();
    let db = load(std::path::Path::new(&p), Dimensions::default()).unwrap();
    let fit = memory::fit_mode(&db, Dof::Heave, 0.0);
    println!("order {} err {:?} dt {} n {}", fit.state_space.order(), fit.error, fit.kernel.dt_s, fit.kernel.values.len());
    let b = db.damping_of(Dof::Heave);
    let a = db.added_mass_of(Dof::Heave);
    for (k, &w) in db.omega_rad_s.iter().enumerate().step_by(8) {
        let r = fit.state_space.frequency_response(w);
        println!("{w:.3} B {:.2} fit {:.2}  A {:.2} fit {:.2}", b[k], r.re, a[k], fit.added_mass_inf_time_domain + r.im / w);
    }
}
