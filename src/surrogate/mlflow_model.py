"""The registered MLflow model, logged as code (MLflow "models from code"): loading it runs this
file and reads the weights with torch.load(weights_only=True); nothing is unpickled."""

import mlflow
import pandas as pd
from mlflow.pyfunc import PythonModel


class SurrogatePyfunc(PythonModel):
    """Serves Surrogate predictions for a DataFrame with columns a, h, F, a1, a2, e2."""

    def load_context(self, context) -> None:  # MLflow's PythonModelContext
        from surrogate.training import load_model

        self.net, self.meta = load_model(context.artifacts["model_dir"])

    def predict(self, context, model_input: pd.DataFrame, params=None) -> pd.DataFrame:
        from surrogate.training import predict_frame

        return predict_frame(self.net, model_input)


mlflow.models.set_model(SurrogatePyfunc())
