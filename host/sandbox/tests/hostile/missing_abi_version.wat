(module
  (func (export "step") (param f64) (result f64) (f64.const 0)))
