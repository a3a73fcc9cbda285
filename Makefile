PY_ENV := MUJOCO_GL=egl PYOPENGL_PLATFORM=egl

.PHONY: demo test setup

## make demo: one simulated catch, outcome printed, video + plot written to out/demo
demo:
	@bash scripts/setup.sh runtime
	@$(PY_ENV) bash scripts/demo.sh

## make test: lint, types and the whole test suite
test:
	@bash scripts/test.sh
