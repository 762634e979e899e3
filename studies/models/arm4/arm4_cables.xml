<?xml version="1.0" encoding="utf-8"?>
<!-- taut study model (CASPR schema, taut's own numbers): a 4-DoF tendon-driven arm, spherical shoulder and elbow, 9 cables -->
<cables default_cable_set="muscles">
  <cable_set id="muscles">
    <cable_ideal name="shoulder front" attachment_reference="joint">
      <properties>
        <force_min>5</force_min>
        <force_max>400</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>0.14 0.03 1.52</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>0.04 -0.02 -0.1</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="shoulder back" attachment_reference="joint">
      <properties>
        <force_min>5</force_min>
        <force_max>400</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>-0.14 -0.03 1.52</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>-0.04 0.02 -0.1</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="shoulder left" attachment_reference="joint">
      <properties>
        <force_min>5</force_min>
        <force_max>400</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>-0.03 0.14 1.52</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>0.02 0.04 -0.1</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="shoulder right" attachment_reference="joint">
      <properties>
        <force_min>5</force_min>
        <force_max>400</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>0.03 -0.14 1.52</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>-0.02 -0.04 -0.1</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="shoulder front low" attachment_reference="joint">
      <properties>
        <force_min>5</force_min>
        <force_max>400</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>0.12 -0.08 1.28</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>0.035 0.0 -0.14</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="shoulder back low" attachment_reference="joint">
      <properties>
        <force_min>5</force_min>
        <force_max>400</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>-0.12 0.08 1.28</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>-0.035 0.0 -0.14</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="biceps" attachment_reference="joint">
      <properties>
        <force_min>5</force_min>
        <force_max>400</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>1</link>
          <location>0.03 0 -0.05</location>
        </attachment>
        <attachment>
          <link>2</link>
          <location>0.025 0 -0.06</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="triceps" attachment_reference="joint">
      <properties>
        <force_min>5</force_min>
        <force_max>400</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>1</link>
          <location>-0.03 0 -0.05</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>-0.035 0 -0.29</location>
        </attachment>
        <attachment>
          <link>2</link>
          <location>-0.02 0 0.03</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="biarticular" attachment_reference="joint">
      <properties>
        <force_min>5</force_min>
        <force_max>400</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>0.1 0 1.45</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>0.045 0 -0.15</location>
        </attachment>
        <attachment>
          <link>2</link>
          <location>0.03 0 -0.08</location>
        </attachment>
      </attachments>
    </cable_ideal>
  </cable_set>
</cables>
