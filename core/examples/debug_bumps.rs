use sonarmap_core::explore::{Explorer, ExploreParams, RobotConfig};
use sonarmap_core::world::World;
fn main() {
    let name = std::env::args().nth(1).unwrap_or("corridors".into());
    let text = std::fs::read_to_string(format!("worlds/{name}.json")).unwrap();
    let w = World::from_json(&text).unwrap();
    let mut e = Explorer::new(&w, RobotConfig::default(), ExploreParams { sequences: 3000, ..Default::default() }, 11).unwrap();
    let mut last = 0;
    let mut shown = 0;
    while let Some(i) = e.step_sequence() {
        let s = e.stats();
        if s.bumps > last && shown < 8 {
            shown += 1;
            let m = &e.dataset().meta()[i];
            let p = m.start_pose.unwrap();
            println!("seq {i} start ({:.0},{:.0}) hd {:.0} action {} avoid {} region {:?}", p.x_cm, p.y_cm, p.heading_rad.to_degrees(), e.dataset().action_label(m.action), m.avoid, m.region);
            if i > 0 { let pm = &e.dataset().meta()[i-1]; let pp = pm.start_pose.unwrap(); println!("   prev start ({:.0},{:.0}) hd {:.0} action {} avoid {}", pp.x_cm, pp.y_cm, pp.heading_rad.to_degrees(), e.dataset().action_label(pm.action), pm.avoid);
              let seq = e.dataset().sequence(i-1); println!("   prev last scan {:?}", &seq[36..48].iter().map(|v| v.round()).collect::<Vec<_>>()); }
        }
        last = s.bumps;
    }
    println!("{:?}", e.stats());
}
