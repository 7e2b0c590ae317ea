# diameshd's flags, as environment variables that the StatefulSet's args
# expand ($(VAR)). After editing: kubectl rollout restart statefulset/diamesh
apiVersion: v1
kind: ConfigMap
metadata:
  name: diamesh-config
  labels:
    app.kubernetes.io/name: diamesh
data:
  # The probes and the Service use port 50051: change them together.
  DIAMESHD_LISTEN: "0.0.0.0:50051"
  # fsync the WAL before answering: an acknowledged refinement survives a node crash.
  DIAMESHD_SYNC: "true"
  DIAMESHD_MAX_MESSAGE_BYTES: "67108864"
  DIAMESHD_MAX_CELLS: "50000000"
