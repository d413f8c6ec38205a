use lissom_otg::{Input, Synchronization, Trajectory};
#[test]
fn scratch() {
    for sync in [Synchronization::Phase, Synchronization::None] {
        let mut input = Input::new(1);
        input.current_position[0] = -1.7196109090652687;
        input.current_velocity[0] = 0.1291153400793077;
        input.current_acceleration[0] = 2.3054424252071373;
        input.max_velocity[0] = 0.8641617120913092;
        input.max_acceleration[0] = 2.305442425204206;
        input.max_jerk[0] = 21.34850070739312;
        input.synchronization = sync;
        input.cycle_s = 0.01;
        let mut t = Trajectory::new();
        println!("{sync:?} {:?}", lissom_otg::plan(&input, &mut t));
        for da in [0.0, -3e-12, -1e-11, 1e-11] {
            input.current_acceleration[0] = 2.305442425204206 + da;
            println!(" a = amax{da:+e}: {:?}", lissom_otg::plan(&input, &mut t).map(|_| t.duration_s()));
        }
    }
}
