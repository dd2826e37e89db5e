# Top-level tasks; the work is done by the scripts they call.
#   make reproduce  - docs/REPORT.md + docs/report/*.png from the shipped models and scenarios (about 30 min: the null-space benchmark on two arms is 15–20 of them)
#   make retrain    - retrain the shipped models of thesis Table 6.1: the compact defaults into models/ and the thesis-sized ones into models/thesis/ (long: see REPORT.md)
#   make test       - every test (scripts/test.sh)
MODELS := m1_2dof_x_identity m2_3dof_xy_identity m3_3dof_x_identity m4_4dof_xy_identity m5_3dof_x_inverse_mass

.PHONY: reproduce retrain test

reproduce:
	bash scripts/reproduce.sh

retrain:
	bash scripts/setup.sh
	@start=$$(date +%s); for m in $(MODELS); do \
	  echo "[retrain] $$m (trainer/configs/$$m.toml -> models/$$m)"; \
	  .venv/bin/python -m osmc_trainer train trainer/configs/$$m.toml --out models/$$m || exit 1; \
	  if [ -f trainer/configs/thesis/$$m.toml ]; then \
	    echo "[retrain] $$m thesis-sized (trainer/configs/thesis/$$m.toml -> models/thesis/$$m)"; \
	    .venv/bin/python -m osmc_trainer train trainer/configs/thesis/$$m.toml --out models/thesis/$$m || exit 1; \
	  fi; \
	done; echo "[retrain] all five models in $$(( $$(date +%s) - start )) s; make reproduce to update docs/REPORT.md"

test:
	bash scripts/test.sh
