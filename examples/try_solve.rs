use codend::scene::{Scene, SceneConfig};
fn main() {
    let name = std::env::args().nth(1).unwrap_or("paper-circle".into());
    let cfg = SceneConfig::builtin(&name).unwrap();
    let t = std::time::Instant::now();
    let mut k = 0;
    let s = Scene::new_with(&cfg, None, &mut |p| { k+=1; eprintln!("{:3} f={:.9e} r={:.3e} step={:.3}", p.iteration, p.value, p.residual, p.step) });
    match s {
        Ok(s) => { let o = s.outputs(); println!("{:?}\n{:?}\n{:.3}s", o, s.last_report(), t.elapsed().as_secs_f64()); }
        Err(e) => println!("ERR {e} {:.3}s", t.elapsed().as_secs_f64()),
    }
}
