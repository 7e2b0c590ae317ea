# Clients connect to diamesh:50051 (plaintext gRPC, bearer token).
apiVersion: v1
kind: Service
metadata:
  name: diamesh
  labels:
    app.kubernetes.io/name: diamesh
spec:
  type: ClusterIP
  selector:
    app.kubernetes.io/name: diamesh
  ports:
    - name: grpc
      port: 50051
      targetPort: grpc
      protocol: TCP
      appProtocol: grpc
---
# The StatefulSet's governing service: stable per-pod DNS names
# (diamesh-0.diamesh-headless).
apiVersion: v1
kind: Service
metadata:
  name: diamesh-headless
  labels:
    app.kubernetes.io/name: diamesh
spec:
  clusterIP: None
  selector:
    app.kubernetes.io/name: diamesh
  ports:
    - name: grpc
      port: 50051
      targetPort: grpc
      protocol: TCP
      appProtocol: grpc
