// Tunes through the real ddrive-server: started, polled to the end, refused, cancelled.
#include "server_harness.h"

namespace ddrive::testing {
namespace {

// Two short lab-robot-like scenarios, the q weights tied, a few evaluations.
json small_tune(int evaluations) {
  return json{
      {"suite",
       {{"scenarios",
         json::array({{{"name", "figure-8"}, {"config", {{"duration", 5}}}},
                      {{"name", "lagging"},
                       {"config", {{"duration", 5}, {"plant", {{"motor_lag", 0.06}}}}}}})},
        {"seeds", {1}}}},
      {"parameters",
       json::array(
           {{{"pointer", {"/lqr/q/0", "/lqr/q/1"}}, {"range", {0.1, 100}}, {"scale", "log"}}})},
      {"objective", {{"figures", {{"mean_error_after_2s", 1}}}}},
      {"budget", {{"evaluations", evaluations}}}};
}

TEST(TuneServer, AJobRunsToItsAnswerThroughTheServer) {
  ServerProcess server({"--threads", "1"});
  Client client(server.port());
  const Reply started = client.post("/api/v1/tune/jobs", small_tune(12).dump());
  ASSERT_EQ(started.status, 202) << started.body;
  const std::string id = started.json_body()["id"];
  EXPECT_EQ(started.header(http::field::location), "/api/v1/tune/jobs/" + id);
  // The I/O thread answers while the tune runs on its worker.
  EXPECT_EQ(client.get("/healthz").status, 200);
  json job;
  ASSERT_TRUE(eventually([&] {
    job = client.get("/api/v1/tune/jobs/" + id).json_body();
    return job["state"] != "running";
  }));
  ASSERT_EQ(job["state"], "done") << job.dump();
  const json& result = job["result"];
  EXPECT_EQ(result["evaluations"], 12);
  EXPECT_EQ(result["trace"].size(), 12U);
  EXPECT_EQ(job["trace"], result["trace"]);
  EXPECT_LE(result["best"]["objective"].get<double>(), result["base"]["objective"].get<double>());
  EXPECT_EQ(result["best"]["rows"].size(), 2U);
  // Seeds 2 and 3: the lagging scenario per seed, the figure-8 (no random plant) once for both.
  EXPECT_EQ(result["validation"]["best"]["rows"].size(), 3U);
  // Only the trace after the first 10.
  EXPECT_EQ(client.get("/api/v1/tune/jobs/" + id + "?since=10").json_body()["trace"].size(), 2U);
}

TEST(TuneServer, TheServerRefusesBadTunesAndCancels) {
  ServerProcess server;
  Client client(server.port());
  json bad = small_tune(5);
  bad["parameters"][0]["range"] = {0, 100};
  const Reply refused = client.post("/api/v1/tune/jobs", bad.dump());
  EXPECT_EQ(refused.status, 422);
  EXPECT_EQ(refused.json_body()["pointer"], "/parameters/0/range/0");
  bad = small_tune(5);
  bad["suite"]["seeds"] = json::array();
  for (int i = 0; i < 17; ++i) bad["suite"]["seeds"].push_back(i);
  EXPECT_EQ(client.post("/api/v1/tune/jobs", bad.dump()).status, 413);

  const Reply started = client.post("/api/v1/tune/jobs", small_tune(5000).dump());
  ASSERT_EQ(started.status, 202) << started.body;
  const std::string id = started.json_body()["id"];
  EXPECT_EQ(client.post("/api/v1/tune/jobs", small_tune(5).dump()).status, 429);
  ASSERT_TRUE(eventually(
      [&] { return client.get("/api/v1/tune/jobs/" + id).json_body()["done"].get<int>() >= 2; }));
  EXPECT_EQ(client.request(http::verb::delete_, "/api/v1/tune/jobs/" + id).status, 204);
  EXPECT_EQ(client.get("/api/v1/tune/jobs/" + id).status, 404);
  // Cancelled, it no longer holds the one place.
  Reply next;
  ASSERT_TRUE(eventually([&] {
    next = client.post("/api/v1/tune/jobs", small_tune(2).dump());
    return next.status == 202;
  }));
}

}  // namespace
}  // namespace ddrive::testing
