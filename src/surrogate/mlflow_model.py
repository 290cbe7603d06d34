"""The registered MLflow model, logged as code (MLflow "models from code"): loading it with
mlflow.pyfunc (as `mlflow models serve` does) runs this file, then reads the weights with
torch.load(weights_only=True); nothing is unpickled. predict_design loads the weights-only file
beside it instead, and runs no code of the logged model (surrogate.selector_model)."""

import mlflow
import pandas as pd
from mlflow.pyfunc import PythonModel


class SurrogatePyfunc(PythonModel):
    """Serves Surrogate predictions for a DataFrame with columns a, h, F, a1, a2, e2."""

    def load_context(self, context) -> None:  # MLflow's PythonModelContext
        from surrogate.model_files import load_model

        self.net, self.meta = load_model(context.artifacts["model_dir"])

    def predict(self, context, model_input: pd.DataFrame, params=None) -> pd.DataFrame:
        from surrogate.model_files import predict_frame
        from surrogate.queries import check_input_table

        check_input_table(model_input)  # what the FE could not have made gets an error, not a number
        return predict_frame(self.net, model_input)


mlflow.models.set_model(SurrogatePyfunc())
