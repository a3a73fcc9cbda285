PY_ENV := MUJOCO_GL=egl PYOPENGL_PLATFORM=egl

.PHONY: demo test setup lock

## make demo: one simulated catch, outcome printed, video + plot written to out/demo
demo:
	@bash scripts/setup.sh runtime
	@$(PY_ENV) bash scripts/demo.sh

## make test: lint, types and the whole test suite
test:
	@bash scripts/test.sh

## make lock: re-resolve every dependency (runtime and all extras) into constraints/lock.txt, the
## pins that demo and test install with; run it after changing pyproject.toml, commit the file
lock:
	@bash scripts/lock.sh
