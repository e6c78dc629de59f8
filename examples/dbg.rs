fn main() {
    let s = vmitune::Scenario::paper_fig5();
    println!("{:?}", vmitune::predict(&s));
}
