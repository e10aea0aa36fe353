//! Without ONNX Runtime, loading a policy says where tread looked and how to get the library.
//! (Its own test binary: it sets the process's environment.)

#[test]
fn a_missing_runtime_is_named_with_the_fix() {
    std::env::set_var("TREAD_ORT_DYLIB", "/nonexistent/libonnxruntime.so");
    let model = tread_policy::shipped::policy("first-order", "sac").expect("shipped").expect("valid");
    let err = model.session().expect_err("no runtime").to_string();
    assert!(err.contains("/nonexistent/libonnxruntime.so"), "{err}");
    assert!(err.contains("scripts/bootstrap") && err.contains("TREAD_ORT_DYLIB"), "{err}");
}
