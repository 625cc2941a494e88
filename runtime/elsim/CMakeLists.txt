# elsim links every shipped model (elgen_add_simulator generates its registry).
set(model_targets "")
foreach(name IN LISTS ELGEN_SHIPPED_MODEL_NAMES)
  list(APPEND model_targets elgen_model_${name})
endforeach()
elgen_add_simulator(elsim MODELS ${model_targets})
target_compile_options(elsim PRIVATE ${ELGEN_WARNINGS})
