#[test]
fn dbg() {
    let m = lissom_kinematics::lwr4().unwrap();
    let mut poses = vec![lissom_kinematics::Pose::identity(); 8];
    let f = m.link_poses(&[0.0, 0.9, 0.0, -0.6, 0.0, 0.5, 0.0], &mut poses).unwrap();
    for p in &poses { println!("{:?}", p.translation.vector); }
    println!("flange {:?}", f.translation.vector);
}
