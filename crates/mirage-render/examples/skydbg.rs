use mirage_render::sky::{Sky, direction};
use mirage_render::spectrum::luminance;
fn main() {
    let scene = mirage_render::demo::scene("sunset").unwrap();
    let w = mirage_render::scene_world::world(&scene).unwrap();
    println!("exposure {} sun {:?}", w.exposure, w.sky.sun);
    for k in [0usize, 1, 2, 4, 8, 16, 63] { println!("disk[{k}] {:?}", w.light.sun_disk[k]); }
    for e in [0.0, 0.3, 1.0, 3.0, 10.0, 30.0] { let c = w.light.radiance_without_sun(&direction(e, 2.0)); println!("sky e {e}: {:?} Y {}", c, luminance(c)); }
    println!("sun irr {:?}", w.light.sun_irradiance);
    let _ = Sky::new(0.0,0.0,2.0);
}
